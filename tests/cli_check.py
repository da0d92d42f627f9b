"""What every CLI test of bad input checks: SystemExit with status 2 and exactly one line on stderr."""

from __future__ import annotations

from collections.abc import Callable

import pytest


def one_line_error(main: Callable[[list[str]], object], argv: list[str], capture) -> str:  # noqa: ANN001
    """Run main(argv), which must raise SystemExit(2) after writing one line to stderr (captured by `capture`,
    pytest's capsys or capfd); returns that line."""
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capture.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1, err
    return err.rstrip("\n")
