"""The paper's game: the terms (psi, phi, phi_self, J), the pair screens, the augmented
Lagrangian, Player 1 and Player 2, iterated best response, the initialisation and the status enum."""
