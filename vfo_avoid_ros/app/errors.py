"""How a ``vfo_avoid`` command ends: one line on stderr and an exit status.

2: the input is refused (a file, a value, a bag, an output folder: the user can fix it);
1: the run failed (anything else: a bug or the machine); 130: Ctrl-C. No traceback
reaches the user; ``VFO_AVOID_TRACEBACK=1`` in the environment shows it for a bug report.
"""

from __future__ import annotations

import struct
from typing import Tuple, Type

#: exit statuses
BAD_INPUT = 2
FAILED = 1
INTERRUPTED = 130


def input_errors() -> Tuple[Type[BaseException], ...]:
    """Return the exception types that mean "the input is refused" (imported lazily)."""
    from mcap.exceptions import McapError
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag2 import ReaderError
    import yaml
    import zstandard

    return (ValueError, TypeError, LookupError, FileNotFoundError, FileExistsError,
            NotADirectoryError, IsADirectoryError, PermissionError, yaml.YAMLError,
            McapError, AnyReaderError, ReaderError, struct.error, EOFError,
            zstandard.ZstdError, UnicodeDecodeError, RecursionError)


def one_line(err: BaseException) -> str:
    """Return the error's text on one line (a YAML error's marks included)."""
    text = ' '.join(str(err).split())
    if isinstance(err, OSError) and err.filename is not None and not text:
        text = f'{err.filename}: {err.strerror}'
    return text or type(err).__name__


def exit_code(err: BaseException) -> int:
    """Return the exit status for an exception that ended a command."""
    if isinstance(err, KeyboardInterrupt):
        return INTERRUPTED
    return BAD_INPUT if isinstance(err, input_errors()) else FAILED
