#!/usr/bin/python3
"""Unit test of what `verification/run --resume` takes for a finished run
(vlib.Solver._current): a run is reused after its parameter file changed
only when every entry reads as it did (parameters.prm against geompm
--print-parameters), a raised or removed stability guard keeps it, and a
lowered guard or any other changed entry does not.

usage: verification/test_vlib.py GEOMPM_BINARY   (ctest: vlib_resume)"""

import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vlib  # noqa: E402


def main():
    binary = os.path.abspath(sys.argv[1])
    failures = []

    def check(name, got, expected):
        if got != expected:
            failures.append("%s: got %s, expected %s" % (name, got, expected))
        print("%-58s %s" % (name, "ok" if got == expected else "FAILED"))

    tmp = tempfile.mkdtemp(prefix="geompm_test_vlib_")
    try:
        prm = os.path.join(tmp, "scene.prm")
        shutil.copy(os.path.join(vlib.PRM_DIR, "tbar_rate.prm"), prm)
        with open(prm) as f:
            text = f.read()
        guard = [ln for ln in text.splitlines()
                 if ln.strip().startswith("set Maximum speed")]
        assert guard, "tbar_rate.prm sets no MPM/Maximum speed"
        outdir = os.path.join(tmp, "run")
        os.makedirs(outdir)
        cmd = [binary, prm, "-o", outdir, "-s",
               "Materials/clay/Rate parameter mu=0.2"]
        line = " ".join(vlib._quote(c) for c in cmd)
        # the run's own listing: what the executable read (a run writes
        # parameters.prm in this format, with Output/Directory filled in)
        listing = subprocess.run([binary, "--print-parameters", prm, "-s",
                                  "Materials/clay/Rate parameter mu=0.2"],
                                 capture_output=True, text=True, check=True)
        entries = vlib._parameter_entries(listing.stdout)
        check("the listing has the override",
              entries.get("Materials/clay/Rate parameter mu"), "0.2")
        check("the listing has no Output/Directory",
              "Output/Directory" in entries, False)
        with open(os.path.join(outdir, "parameters.prm"), "w") as f:
            f.write(listing.stdout)
        with open(os.path.join(outdir, "command.txt"), "w") as f:
            f.write(line + "\n")
        with open(os.path.join(outdir, "summary.json"), "w") as f:
            f.write('{"status": "completed"}\n')

        solver = vlib.Solver(binary=binary, resume=True)
        check("unchanged file: reused",
              solver._reusable(outdir, line, prm) is not None, True)
        time.sleep(0.05)
        with open(prm, "a") as f:
            f.write("# a comment added after the run\n")
        os.utime(prm, (time.time() + 10, time.time() + 10))
        check("newer file, only a comment more: reused",
              solver._reusable(outdir, line, prm) is not None, True)
        check("another thread count: reused",
              solver._reusable(outdir, line + " -s MPM/Threads=1", prm)
              is not None, True)
        check("another rate parameter: run again",
              solver._same_parameters(
                  outdir, line + " -s 'Materials/clay/Rate parameter mu=0.1'"),
              False)
        g = float(guard[0].split("=")[1].split("#")[0])
        for value, expected in ((2 * g, True), (0, True), (g / 2, False)):
            check("guard %g m/s (the run's %g): %s" %
                  (value, g, "reused" if expected else "run again"),
                  solver._same_parameters(
                      outdir, line + " -s 'MPM/Maximum speed=%g'" % value),
                  expected)
        with open(prm, "a") as f:
            f.write("subsection Time\n  set End time = 1.5\nend\n")
        os.utime(prm, (time.time() + 20, time.time() + 20))
        check("newer file with another End time: run again",
              solver._reusable(outdir, line, prm) is not None, False)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if failures:
        print("\n".join(failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
