"""The notices go through logging: by default ``casadi_pm: <line>`` on stderr (the CLI's and a
notebook's words), or to a program's own logging after route_to_logging()."""

import logging

import pytest

from casadi_pm import notices


@pytest.fixture
def logger_state():
    saved = (list(notices.LOGGER.handlers), notices.LOGGER.propagate, notices.LOGGER.level)
    yield notices.LOGGER
    handlers, notices.LOGGER.propagate, level = saved
    notices.LOGGER.handlers[:] = handlers
    notices.LOGGER.setLevel(level)


def test_default_lines_on_stderr_with_the_prefix(capsys, logger_state):
    notices.notice("warning: the start violates the strokes", "  q1 = 2 above 1.9")
    notices.notice("search: 4 tasks")
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == (
        "casadi_pm: warning: the start violates the strokes\n"
        "casadi_pm:   q1 = 2 above 1.9\n"
        "casadi_pm: search: 4 tasks\n"
    )


def test_a_program_can_keep_the_warnings_only(capsys, logger_state):
    logger_state.setLevel(logging.WARNING)
    notices.notice("search: 4 tasks")
    notices.notice("warning: singular pose 3")
    assert capsys.readouterr().err == "casadi_pm: warning: singular pose 3\n"


def test_routed_to_the_programs_logging(capsys, logger_state):
    class Kept(logging.Handler):
        def __init__(self):
            super().__init__()
            self.records = []

        def emit(self, record):
            self.records.append(record)

    kept = Kept()
    root = logging.getLogger()
    root.addHandler(kept)
    try:
        notices.route_to_logging()
        notices.notice("warning: singular pose 3")
        notices.notice("search: 4 tasks", "second line")
    finally:
        root.removeHandler(kept)
    assert capsys.readouterr().err == ""
    assert [(r.name, r.levelno, r.getMessage()) for r in kept.records] == [
        ("casadi_pm", logging.WARNING, "warning: singular pose 3"),
        ("casadi_pm", logging.INFO, "search: 4 tasks\nsecond line"),
    ]


def test_a_closed_stderr_does_not_stop_the_run(monkeypatch, logger_state):
    class Closed:
        def write(self, text):
            raise ValueError("I/O operation on closed file")

        def flush(self):
            raise ValueError("I/O operation on closed file")

    monkeypatch.setattr("sys.stderr", Closed())
    notices.notice("still running")  # no exception
