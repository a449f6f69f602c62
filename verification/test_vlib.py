#!/usr/bin/python3
"""Unit test of what `verification/run --resume` takes for a finished run
(vlib.Solver._current): a run is reused after its parameter file changed
only when every entry reads as it did (parameters.prm against geompm
--print-parameters), a raised or removed stability guard keeps it, and a
lowered guard or any other changed entry does not; a newer build runs it
again unless --any-build, and summary.json names the build. A completed
run kept in verification/archive (--archive) is restored into an empty
output folder with --resume --any-build only, and only for the same
command and parameters. Solver.completed_run takes another case's run
only when this binary made it with the same command, and a sweep row
passes only with completed runs and a finite error.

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
        coarse = ["-s", "Grid/Number of cells=50, 72", "-s", "Grid/Cell size=0.004",
                  "-s", "Time/Maximum steps=1", "-s", "Output/Progress interval=0",
                  "-s", "Materials/clay/Rate parameter mu=0.2"]

        def one_step_run(name, extra=()):
            """A one-step run into tmp/name, as Solver.run makes it: its
            own parameters.prm and summary.json, and command.txt."""
            outdir = os.path.join(tmp, name)
            cmd = [binary, prm, "-o", outdir] + coarse + list(extra)
            line = " ".join(vlib._quote(c) for c in cmd)
            subprocess.run(cmd, capture_output=True, check=True)
            with open(os.path.join(outdir, "command.txt"), "w") as f:
                f.write(line + "\n")
            return outdir, line

        outdir, line = one_step_run("run")
        with open(os.path.join(outdir, "parameters.prm")) as f:
            entries = vlib._parameter_entries(f.read())
        check("the run's listing has the override",
              entries.get("Materials/clay/Rate parameter mu"), "0.2")
        check("the run's listing has no Output/Directory",
              "Output/Directory" in entries, False)
        unguarded, _ = one_step_run("unguarded", ["-s", "MPM/Maximum speed=0"])

        solver = vlib.Solver(binary=binary, resume=True)
        check("unchanged file: reused",
              solver._reusable(outdir, line, prm) is not None, True)
        version = subprocess.run([binary, "--version"], capture_output=True,
                                 text=True, check=True).stdout.split(None, 1)[1].strip()
        check("summary.json's build is geompm --version's",
              vlib.read_json(os.path.join(outdir, "summary.json")).get("build"), version)
        # a newer build (a copy of the binary, dated later)
        newer = os.path.join(tmp, "geompm_newer")
        shutil.copy(binary, newer)
        os.utime(newer, (time.time() + 5, time.time() + 5))
        check("a newer build: run again",
              vlib.Solver(binary=newer, resume=True)._reusable(outdir, line, prm)
              is not None, False)
        check("a newer build with --any-build: reused",
              vlib.Solver(binary=newer, resume=True, any_build=True)._reusable(
                  outdir, line, prm) is not None, True)
        os.remove(newer)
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
        check("a run without a guard, now guarded: run again",
              solver._same_parameters(unguarded, line), False)
        listing = os.path.join(outdir, "parameters.prm")
        os.utime(listing, (time.time() + 15, time.time() + 15))
        check("parameters.prm newer than the summary: run again",
              solver._same_parameters(outdir, line), False)
        os.utime(listing, (time.time() - 15, time.time() - 15))
        with open(prm, "a") as f:
            f.write("subsection Time\n  set End time = 1.5\nend\n")
        os.utime(prm, (time.time() + 20, time.time() + 20))
        check("newer file with another End time: run again",
              solver._reusable(outdir, line, prm) is not None, False)

        # the archive of completed runs (output and archive roots in tmp)
        vlib.OUTPUT_DIR = os.path.join(tmp, "output")
        vlib.ARCHIVE_DIR = os.path.join(tmp, "archive")
        prm2 = os.path.join(tmp, "scene2.prm")
        shutil.copy(os.path.join(vlib.PRM_DIR, "tbar_rate.prm"), prm2)
        out2 = os.path.join(vlib.OUTPUT_DIR, "case", "run")
        over = [tuple(e.split("=", 1)) for e in coarse[1::2]]
        first = vlib.Solver(binary=binary, archive=True).run(prm2, out2, over)
        # completed_run (another case's run taken as it stands, e.g.
        # runout_physical's use of runout_rotated's): the same command and
        # a run newer than the binary, never an earlier build's
        check("completed_run: this binary's run of the command",
              vlib.Solver(binary=binary).completed_run(prm2, out2, over) is not None, True)
        check("completed_run: another override: none",
              vlib.Solver(binary=binary).completed_run(
                  prm2, out2, over + [("Materials/clay/Rate parameter mu", "0.1")]) is None,
              True)
        copy = os.path.join(tmp, "geompm_copy")
        shutil.copy(binary, copy)
        out3 = os.path.join(tmp, "copy_run")
        vlib.Solver(binary=copy).run(prm2, out3, over)
        check("completed_run: another binary's command: none",
              vlib.Solver(binary=binary).completed_run(prm2, out3, over) is None, True)
        os.utime(copy, (time.time() + 30, time.time() + 30))
        check("completed_run: the binary rebuilt since: none, even with --any-build",
              vlib.Solver(binary=copy, resume=True, any_build=True).completed_run(
                  prm2, out3, over) is None, True)
        os.remove(copy)
        # a sweep row passes only with completed runs and a finite error
        import importlib.machinery
        import importlib.util
        loader = importlib.machinery.SourceFileLoader("verification_run",
                                                      os.path.join(vlib.HERE, "run"))
        run_tool = importlib.util.module_from_spec(
            importlib.util.spec_from_loader(loader.name, loader))
        loader.exec_module(run_tool)
        for err, status, expected in ((0.01, "completed", True), (0.0, "completed", True),
                                      (float("nan"), "completed", False),
                                      (float("inf"), "completed", False),
                                      (None, "completed", False), (0.01, "failed", False),
                                      (0.01, None, False)):
            check("sweep row, error %s, %s: %s" % (err, status, "pass" if expected else "fail"),
                  run_tool.row_usable({"error": err, "status": status}), expected)
        arch = os.path.join(vlib.ARCHIVE_DIR, "case", "run")
        check("--archive: the run's small files are kept",
              sorted(os.listdir(arch)), sorted(vlib.ARCHIVED_FILES))
        with open(os.path.join(arch, "command.txt")) as f:
            kept = f.read()
        check("the kept command has no absolute path under the repository",
              vlib.ROOT + os.sep in kept, False)
        shutil.rmtree(vlib.OUTPUT_DIR)  # a new checkout: no output folders
        again = vlib.Solver(binary=binary, resume=True).run(prm2, out2, over)
        check("no output, --resume alone: run again", again.archived, False)
        shutil.rmtree(vlib.OUTPUT_DIR)
        back = vlib.Solver(binary=binary, resume=True, any_build=True).run(prm2, out2, over)
        check("no output, --resume --any-build: restored", back.archived, True)
        check("the restored run's summary is the kept one",
              back.summary.get("steps") == first.summary.get("steps") and
              back.summary.get("wall_seconds") == first.summary.get("wall_seconds"), True)
        check("the restored run is reused as it stands",
              vlib.Solver(binary=binary, resume=True, any_build=True)._reusable(
                  out2, " ".join(vlib._quote(c) for c in back.command), prm2)
              is not None, True)
        check("the result lists where it came from",
              back.record().get("from_archive"), os.path.relpath(arch, vlib.ROOT))
        shutil.rmtree(vlib.OUTPUT_DIR)
        other = vlib.Solver(binary=binary, resume=True, any_build=True).run(
            prm2, out2, over + [("Materials/clay/Rate parameter mu", "0.1")])
        check("another override: not restored", other.archived, False)
        shutil.rmtree(vlib.OUTPUT_DIR)
        with open(prm2, "a") as f:
            f.write("subsection Time\n  set End time = 1.5\nend\n")
        edited = vlib.Solver(binary=binary, resume=True, any_build=True).run(prm2, out2, over)
        check("the file's entries changed since: not restored", edited.archived, False)
        outside = os.path.join(tmp, "study")
        vlib.Solver(binary=binary, archive=True).run(prm2, outside, over)
        check("a run outside verification/output: not archived",
              sorted(os.listdir(vlib.ARCHIVE_DIR)), ["case"])
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if failures:
        print("\n".join(failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
