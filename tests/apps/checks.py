"""What the analysis scripts' check scripts share: a list of failed checks and the report at the end.

    check = Checks("progress_summary_check")
    check(value == expected, f"what differs: {value}")
    sys.exit(check.report())   # prints every failure, then one line; 0 when all hold, else 1

    code, out, err = run_main(script.main, "DIR", "--json", "F")   # a script's main() in-process
"""

import contextlib
import io


def run_main(main, *argv):
    """(exit code, stdout, stderr) of an analysis script's main(argv) run in this process."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


class Checks:
    def __init__(self, name):
        self.name = name
        self.failures = []

    def __call__(self, ok, what):
        if not ok:
            self.failures.append(what)
        return ok

    def report(self):
        for f in self.failures:
            print("FAIL:", f)
        print(f"{self.name}: " + (f"{len(self.failures)} failed" if self.failures else "all checks hold"))
        return 1 if self.failures else 0
