"""Run the ``crplan`` command in-process, as the tests of several commands do."""

from crplan.cli.main import main


def run(capsys, *argv):
    """``(exit code, stdout, stderr)`` of ``crplan *argv`` (argparse's exits included)."""
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err
