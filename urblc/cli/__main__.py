"""``python -m urblc.cli``: the same as the ``urblc`` command."""

from urblc.cli import main

main()
