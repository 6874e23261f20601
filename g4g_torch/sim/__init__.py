"""The MuJoCo disturbance test: the scene, the grasp controller and the evaluation."""
