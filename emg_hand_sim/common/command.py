"""What the package's commands (``emg-train``, ``emg-calibrate``) share: how they end."""
from __future__ import annotations

import sys
from typing import Callable


def command_main(prog: str, run: Callable[[], int]) -> None:
    """Run a command and exit with its code: a bad file, folder, config or argument
    (ValueError, OSError, or SystemExit with a message) is one line on stderr and exit
    code 2, never a traceback."""
    try:
        code = run()
    except (ValueError, OSError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        code = 2
    except SystemExit as exc:
        if not isinstance(exc.code, str):
            raise
        print(exc.code, file=sys.stderr)
        code = 2
    sys.exit(code)
