"""Shared by the command-line tests in this directory: the driver that runs a list of cases."""


def run_cases(cases, arg):
    """Calls every case function with `arg`; each returns an object with `name` and `problems`
    (a list of strings, empty when the case passed). Prints one line per case and the problems
    of the failed ones; returns the exit status (1 if any failed)."""
    passed = failed = 0
    for fn in cases:
        c = fn(arg)
        if c.problems:
            failed += 1
            print(f"FAIL {c.name}")
            for p in c.problems:
                print(f"     {p}")
        else:
            passed += 1
            print(f"ok   {c.name}")
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0
