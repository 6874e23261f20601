"""``python -m g4g_torch.cli``: the ``g4g`` command."""
import sys

from g4g_torch.cli.main import main

sys.exit(main())
