"""The ``g4g`` command line (:func:`g4g_torch.cli.main.main`)."""
