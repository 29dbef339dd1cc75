"""``python -m sedtrack`` is the ``sedtrack`` command."""

from sedtrack.cli import main

raise SystemExit(main())
