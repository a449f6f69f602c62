"""Shared machinery of the geompm verification suite.

- running the solver (``Solver.run``) into an output folder and collecting
  ``summary.json``, ``series.csv`` and ``points_final.csv``;
- reading those files robustly (missing files, extra columns);
- the ``CaseContext`` a case function fills with measured values and checks;
- writing the result JSON in the format of VERIFICATION.md.

Only the standard library and numpy are used here (matplotlib only in the
sweep plot, imported lazily).
"""

import contextlib
import csv
import datetime
import json
import math
import os
import re
import shlex
import shutil
import subprocess
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PRM_DIR = os.path.join(ROOT, "prm")
OUTPUT_DIR = os.path.join(HERE, "output")
RESULTS_DIR = os.path.join(HERE, "results")
# completed long runs kept in git (summary, series, parameters, command):
# archive/<case>/<run>/ mirrors output/<case>/<run>/ (Solver.archive)
ARCHIVE_DIR = os.path.join(HERE, "archive")
ARCHIVED_FILES = ("command.txt", "parameters.prm", "summary.json", "series.csv")
COPIED_FILES = ARCHIVED_FILES[1:]  # as they are; command.txt is rewritten


class SolverFailure(Exception):
    """A solver run that did not complete; carries the RunResult."""

    def __init__(self, result):
        Exception.__init__(self, result.message)
        self.result = result


# --------------------------------------------------------------------------
# reading output files


def read_csv_columns(path):
    """Read a CSV with a header row into {column name: float numpy array}.

    Non-numeric cells become NaN; short rows are padded with NaN; extra
    columns are kept. Returns None when the file is missing or empty."""
    if not os.path.isfile(path):
        return None
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        return None
    header = [h.strip() for h in rows[0]]
    data = {h: [] for h in header}
    for r in rows[1:]:
        for i, h in enumerate(header):
            c = r[i].strip() if i < len(r) else ""
            try:
                data[h].append(float(c))
            except ValueError:
                data[h].append(float("nan"))
    return {h: np.array(v, dtype=float) for h, v in data.items()}


def case_solver(name):
    """The solver a case or sweep row runs unless it names one: the FE for
    a `<case>_fe` case, else the MPM."""
    return "FE" if str(name).endswith("_fe") else "MPM"


def read_json(path):
    if not os.path.isfile(path):
        return None
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def column(table, name, what="series.csv"):
    """table[name], or a clear error naming the file and the columns."""
    if table is None:
        raise KeyError("%s is missing or empty" % what)
    if name not in table:
        raise KeyError("%s has no column '%s' (columns: %s)"
                       % (what, name, ", ".join(table)))
    return table[name]


# --------------------------------------------------------------------------
# running the solver


class RunResult:
    def __init__(self, label, outdir):
        self.label = label
        self.outdir = outdir
        self.returncode = None
        self.archived = False  # restored from verification/archive
        self.summary = {}
        self.message = ""
        self.command = []
        self.elapsed = 0.0  # wall time measured here (fallback)

    @property
    def ok(self):
        return (self.returncode == 0 and
                self.summary.get("status", "completed") == "completed")

    @property
    def wall_seconds(self):
        w = self.summary.get("wall_seconds")
        try:
            return float(w)
        except (TypeError, ValueError):
            return float(self.elapsed)

    @property
    def steps(self):
        return self.summary.get("steps")

    @property
    def points(self):
        return self.summary.get("points")

    @property
    def time(self):
        return self.summary.get("time")

    def series(self):
        return read_csv_columns(os.path.join(self.outdir, "series.csv"))

    def final_points(self):
        return read_csv_columns(os.path.join(self.outdir, "points_final.csv"))

    def record(self):
        """A short dict for the result JSON."""
        d = {"label": self.label,
             "output": os.path.relpath(self.outdir, ROOT),
             "returncode": self.returncode,
             "status": self.summary.get("status"),
             "wall_seconds": self.wall_seconds,
             "steps": self.steps,
             "points": self.points,
             "time": self.time}
        if self.archived and _archive_dir(self.outdir):
            d["from_archive"] = os.path.relpath(_archive_dir(self.outdir), ROOT)
        for k in ("build", "cells", "threads", "point_updates_per_second_per_core",
                  "bytes_per_point"):
            if k in self.summary:
                d[k] = self.summary[k]
        if not self.ok:
            d["message"] = self.message
        return d


class Solver:
    def __init__(self, binary=None, timeout=None, verbose=False,
                 dry_run=False, resume=False, any_build=False, archive=False):
        if binary is None:
            binary = os.environ.get("GEOMPM_BIN",
                                    os.path.join(ROOT, "build", "geompm"))
        self.binary = os.path.abspath(binary)
        self.timeout = timeout
        self.verbose = verbose
        # dry_run: write each run's command.txt and print it, run nothing
        # (a long case's variants can then run side by side, and
        # resume collects them); resume: reuse a completed run of the same
        # command made since the binary and the parameter file last changed
        self.dry_run = dry_run
        self.resume = resume
        # any_build (with resume): runs an earlier build of the solver made
        # count too (summary.json's "build" says which), and so do the
        # completed runs kept in verification/archive (restored into the
        # output folder when their command and parameters are the same)
        self.any_build = any_build
        # archive: copy each completed run (new, reused or restored) into
        # verification/archive, so that a later checkout, which has no
        # output folders, can take it with --resume --any-build
        self.archive = archive

    def _current(self, outdir, name, command_line, prm_path):
        """outdir/name was written by a run of this command since the binary
        last changed (with any_build: by any build), and since the parameter file last changed or with the
        entries it gives now (parameters.prm). The thread count (GEOMPM_THREADS,
        -s MPM/Threads=N) does not count: it changes round-off, not the
        model, and a --resume without the GEOMPM_THREADS of the runs it
        collects would otherwise run them all again, emptying their folders
        (each run's summary.json keeps the threads it ran on)."""
        try:
            with open(os.path.join(outdir, "command.txt")) as f:
                if _without_threads(f.read().strip()) != \
                        _without_threads(command_line):
                    return False
            t = os.path.getmtime(os.path.join(outdir, name))
            if t < os.path.getmtime(self.binary) and not self.any_build:
                return False
            if t >= os.path.getmtime(prm_path):
                return True
        except OSError:
            return False
        # the parameter file changed since: the run is still current when
        # its parameters.prm (every entry as the run read it) equals what
        # the file and the -s overrides give now, so that an edited
        # comment (or a raised MPM/Maximum speed) does not send hours of
        # runs round again
        return self._same_parameters(outdir, command_line, name)

    def _same_parameters(self, outdir, command_line, name="summary.json"):
        try:
            listing_path = os.path.join(outdir, "parameters.prm")
            # every start of the solver rewrites parameters.prm (a refused
            # --restart too): it describes outdir/name only if older
            if os.path.getmtime(listing_path) > \
                    os.path.getmtime(os.path.join(outdir, name)):
                return False
        except OSError:
            return False
        return self._parameters_match(listing_path, command_line)

    def _parameters_match(self, listing_path, command_line):
        """The entries of the parameter listing at listing_path (a run's
        parameters.prm) equal those that command_line's file and -s
        overrides give now (geompm --print-parameters), the stability
        guard aside (below)."""
        try:
            with open(listing_path) as f:
                used = _parameter_entries(f.read())
            cmd = shlex.split(command_line)
            # cmd = binary prm -o outdir [-s entry]...
            listing = subprocess.run(
                [cmd[0], "--print-parameters"] + cmd[1:2] + cmd[4:],
                capture_output=True, text=True, timeout=120)
        except (OSError, ValueError, subprocess.TimeoutExpired):
            return False
        if listing.returncode != 0:
            return False
        now = _parameter_entries(listing.stdout)
        # the stability guard shapes nothing it did not stop: a run made
        # under a guard g (>0) is the run under any higher guard, or none
        # (a restart may only raise it, checkpoint.cc, so parameters.prm
        # has the highest guard the run ran under)
        guard = "MPM/Maximum speed"
        g_used, g_now = used.pop(guard, "0"), now.pop(guard, "0")
        try:
            guard_ok = g_used == g_now or (
                float(g_used) > 0 and
                (float(g_now) == 0 or float(g_now) >= float(g_used)))
        except ValueError:
            guard_ok = False
        return guard_ok and used == now

    def _reusable(self, outdir, command_line, prm_path):
        if not self._current(outdir, "summary.json", command_line, prm_path):
            return None
        summary = read_json(os.path.join(outdir, "summary.json")) or {}
        return summary if summary.get("status") == "completed" else None

    def _restore(self, outdir, command_line):
        """A completed run of command_line kept in verification/archive
        (any build, so with any_build only): copy its files into outdir
        (emptied of other files) and return its summary, or None. Its
        command must be the same (paths under the repository and the
        thread count aside) and its parameters.prm what the file and the
        overrides give now."""
        arch = _archive_dir(outdir)
        if arch is None:
            return None
        try:
            with open(os.path.join(arch, "command.txt")) as f:
                archived = f.read().strip()
        except OSError:
            return None
        if _portable(_without_threads(archived).split(" ", 1)[-1]) != \
                _portable(_without_threads(command_line).split(" ", 1)[-1]):
            return None
        summary = read_json(os.path.join(arch, "summary.json")) or {}
        if summary.get("status") != "completed" or \
                not os.path.isfile(os.path.join(arch, "series.csv")) or \
                not self._parameters_match(os.path.join(arch, "parameters.prm"),
                                           command_line):
            return None
        _remove_files(outdir)
        for name in COPIED_FILES:
            shutil.copyfile(os.path.join(arch, name), os.path.join(outdir, name))
        with open(os.path.join(outdir, "command.txt"), "w") as f:
            f.write(command_line + "\n")
        # parameters.prm no newer than summary.json, as a run leaves them
        now = time.time()
        for name in ARCHIVED_FILES:
            os.utime(os.path.join(outdir, name), (now, now))
        return summary

    def _store(self, outdir):
        """Copy a completed run's small files into verification/archive
        (the command with the repository's path as $ROOT)."""
        arch = _archive_dir(outdir)
        if arch is None:
            return
        os.makedirs(arch, exist_ok=True)
        for name in COPIED_FILES:
            shutil.copyfile(os.path.join(outdir, name), os.path.join(arch, name))
        with open(os.path.join(outdir, "command.txt")) as f:
            command_line = f.read().strip()
        with open(os.path.join(arch, "command.txt"), "w") as f:
            f.write(_portable(command_line) + "\n")

    def _restartable(self, outdir, command_line, prm_path):
        """A run of the same command that was stopped (killed, or the
        session ended) after writing checkpoint.bin (Output/Checkpoint
        interval) with this binary and parameter file: go on from it."""
        return self._current(outdir, "checkpoint.bin", command_line, prm_path)

    def _command(self, prm, outdir, overrides):
        """(parameter file path, command list, command line) of a run of
        prm/<prm> into outdir with -s overrides."""
        prm_path = prm if os.path.isabs(prm) else os.path.join(PRM_DIR, prm)
        items = overrides.items() if isinstance(overrides, dict) else \
            (overrides or [])
        cmd = [self.binary, prm_path, "-o", outdir]
        for k, v in items:
            cmd += ["-s", "%s=%s" % (k, v)]
        # GEOMPM_THREADS=N: every run on N threads (two suites side by side)
        if os.environ.get("GEOMPM_THREADS"):
            cmd += ["-s", "MPM/Threads=%d" % int(os.environ["GEOMPM_THREADS"])]
        return prm_path, cmd, " ".join(_quote(c) for c in cmd)

    def completed_run(self, prm, outdir, overrides=None):
        """The summary of a completed run in outdir of the command that
        run(prm, outdir, overrides) gives, made since this binary and the
        parameter file last changed (or with the entries the file gives
        now), as --resume takes it but never from an earlier build (even
        with any_build); None otherwise. Runs nothing: another case's run
        (e.g. runout_physical's use of runout_rotated's) is taken only
        when it is the run this binary would make."""
        prm_path, cmd, command_line = self._command(prm, outdir, overrides)
        strict = Solver(self.binary)
        return strict._reusable(outdir, command_line, prm_path)

    def run(self, prm, outdir, overrides=None, label=None):
        """Run prm/<prm> into outdir (emptied first) with -s overrides.

        overrides: dict or list of (entry path, value). Never raises for a
        failed run: returns a RunResult whose .ok is False and .message says
        why."""
        prm_path, cmd, command_line = self._command(prm, outdir, overrides)
        res = RunResult(label or os.path.basename(outdir), outdir)
        res.command = cmd
        if self.resume:
            summary = self._reusable(outdir, command_line, prm_path)
            if summary is None and self.any_build and not self.dry_run:
                summary = self._restore(outdir, command_line)
                res.archived = summary is not None
            if summary is not None:
                if self.verbose:
                    print("    (%s: %s)" % (
                        "restored from the archive" if res.archived else "reused",
                        os.path.relpath(outdir, ROOT)), flush=True)
                res.returncode = 0
                res.summary = summary
                if self.archive and not res.archived:
                    self._store(outdir)
                return res
        restart = self.resume and not self.dry_run and \
            self._restartable(outdir, command_line, prm_path)
        if restart:
            # the folder keeps the stopped run's files; --restart rewrites
            # series.csv and the snapshot index as they were at the checkpoint
            cmd = cmd + ["--restart"]
            if self.verbose:
                print("    (going on from %s)" % os.path.relpath(
                    os.path.join(outdir, "checkpoint.bin"), ROOT), flush=True)
        else:
            # empty the folder of old output files (sub-folders, which
            # hold other variants of the case, stay)
            _remove_files(outdir)
            with open(os.path.join(outdir, "command.txt"), "w") as f:
                f.write(command_line + "\n")
        if self.verbose or self.dry_run:
            print("    $ " + " ".join(_quote(os.path.relpath(c, ROOT)
                                             if c.startswith(ROOT) else c)
                                      for c in cmd), flush=True)
        if self.dry_run:
            res.returncode = -1
            res.message = "dry run"
            return res
        if not os.path.isfile(self.binary) or \
                not os.access(self.binary, os.X_OK):
            res.returncode = -1
            res.message = "solver binary not found: %s" % self.binary
            return res
        if not os.path.isfile(prm_path):
            res.returncode = -1
            res.message = "parameter file not found: %s" % prm_path
            return res
        log_path = os.path.join(outdir, "solver.log")
        t0 = time.time()
        try:
            with open(log_path, "a" if restart else "w") as log:
                p = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT,
                                   cwd=ROOT, timeout=self.timeout)
            res.returncode = p.returncode
        except subprocess.TimeoutExpired:
            res.returncode = -9
            res.message = "timed out after %s s" % self.timeout
        except OSError as e:
            res.returncode = -1
            res.message = "could not start the solver: %s" % e
        res.elapsed = time.time() - t0
        res.summary = read_json(os.path.join(outdir, "summary.json")) or {}
        if self.archive and res.ok:
            self._store(outdir)
        if not res.ok and not res.message:
            msg = res.summary.get("message") or ""
            status = res.summary.get("status")
            if not msg:
                msg = _tail(log_path)
            res.message = "exit code %s%s: %s" % (
                res.returncode,
                (", status '%s'" % status) if status else "", msg)
        return res


def _remove_files(folder):
    """Make folder, or remove the files in it (sub-folders, which hold
    other variants of a case, stay)."""
    os.makedirs(folder, exist_ok=True)
    for name in os.listdir(folder):
        path = os.path.join(folder, name)
        if os.path.isfile(path) or os.path.islink(path):
            os.remove(path)


def _archive_dir(outdir):
    """verification/archive/<case>/<run> for output/<case>/<run>; None for a
    folder outside verification/output (a study's)."""
    rel = os.path.relpath(os.path.abspath(outdir), OUTPUT_DIR)
    if rel == os.curdir or rel.startswith(os.pardir):
        return None
    return os.path.join(ARCHIVE_DIR, rel)


def _portable(command_line):
    """command_line with the repository's path written $ROOT."""
    return command_line.replace(ROOT + os.sep, "$ROOT/")


def _without_threads(command_line):
    """command_line without its -s MPM/Threads=N (see Solver._current)."""
    return re.sub(r" -s '?MPM/Threads=\d+'?", "", command_line)


def _parameter_entries(listing):
    """The entries of a parameter listing (geompm's parameters.prm, or
    --print-parameters) as {"Section/Entry": value}, without those that do
    not change the model: the output directory and the thread count."""
    entries, path = {}, []
    for line in listing.splitlines():
        line = line.strip()
        if line.startswith("subsection "):
            path.append(line[len("subsection "):].strip())
        elif line == "end" and path:
            path.pop()
        elif line.startswith("set "):
            e = line[4:].split(" # default:")[0]
            name, _, value = e.partition("=")
            key = "/".join(path + [name.strip()])
            if key not in ("Output/Directory", "MPM/Threads"):
                entries[key] = value.strip()
    return entries


def _quote(s):
    if s and all(c.isalnum() or c in "/._-=,+" for c in s):
        return s
    return "'" + s.replace("'", "'\\''") + "'"


def _tail(path, n=5):
    try:
        with open(path, errors="replace") as f:
            lines = [l.rstrip() for l in f if l.strip()]
        return " | ".join(lines[-n:]) if lines else "(no output)"
    except OSError:
        return "(no log)"


# --------------------------------------------------------------------------
# case context and results


def _num(x):
    """JSON-safe number: NaN/inf -> None, numpy scalars -> float."""
    if x is None:
        return None
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    try:
        x = float(x)
    except (TypeError, ValueError):
        return x
    return x if math.isfinite(x) else None


def jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [jsonable(v) for v in obj.tolist()]
    if isinstance(obj, str):
        return obj
    return _num(obj)


class Target:
    """A pass criterion: op in '<', '<=', '>', '>=', 'report'."""

    def __init__(self, op, value=None):
        self.op = op
        self.value = value

    def text(self):
        if self.op == "report":
            return "report only"
        if self.op == "in":
            return "in [%g, %g]" % tuple(self.value)
        return "%s %g" % (self.op, self.value)

    def check(self, v):
        if self.op == "report":
            return True
        if v is None or not isinstance(v, (int, float)) or \
                not math.isfinite(v):
            return False
        if self.op == "in":
            return self.value[0] <= v <= self.value[1]
        return {"<": v < self.value, "<=": v <= self.value,
                ">": v > self.value, ">=": v >= self.value}[self.op]

    def as_dict(self):
        d = {"op": self.op, "text": self.text()}
        if self.value is not None:
            d["value"] = self.value
        return d


def lt(v):
    return Target("<", v)


def ge(v):
    return Target(">=", v)


def between(lo, hi):
    return Target("in", [lo, hi])


REPORT = Target("report")


class CaseContext:
    """What a case function works with: runs the solver, and collects the
    measured values, references, targets and details of one case."""

    def __init__(self, case, solver, quick=False, outroot=None):
        self.case = case
        self.solver = solver
        self.quick = quick
        self.outroot = outroot or os.path.join(OUTPUT_DIR, case)
        self.runs = []
        self.primary = None
        self.errors = []
        self.measured = {}
        self.reference = {}
        self.targets = {}
        self.details = {}
        self.resolution = ""

    # -- running
    def run(self, prm, variant=None, overrides=None, primary=False,
            require=True, may_fail=False):
        """Run one scene into output/<case>[/<variant>]. With require=True
        a failed run raises SolverFailure (the case function may catch it,
        otherwise run_case records it); with may_fail=True (a stability
        test that expects some runs to stop) a failed run is neither raised
        nor counted as an error of the case; returns the RunResult."""
        outdir = self.outroot if not variant else \
            os.path.join(self.outroot, variant)
        label = variant or self.case
        if self.solver.verbose:
            print("  running %s/%s ..." % (self.case, label), flush=True)
        r = self.solver.run(prm, outdir, overrides, label=label)
        self.runs.append(r)
        if primary or self.primary is None:
            if primary or r.ok:
                self.primary = r
        if not r.ok and not may_fail:
            self.errors.append("%s: %s" % (label, r.message))
            if require:
                raise SolverFailure(r)
        return r

    # -- recording
    def measure(self, key, value, target=None, reference=None):
        self.measured[key] = _num(value)
        if target is not None:
            self.targets[key] = target
        if reference is not None:
            self.reference[key] = reference

    def expect(self, key, target, reference=None):
        """Declare a target before the value is known (so a failed run
        still lists the check, as failed)."""
        self.targets[key] = target
        if reference is not None:
            self.reference[key] = reference
        self.measured.setdefault(key, None)

    def detail(self, key, value):
        self.details[key] = value

    def error(self, text):
        self.errors.append(text)

    @contextlib.contextmanager
    def section(self, name):
        """Run one part of a case; a failed solver run or a missing or
        unusable output is recorded as an error of the case and the case
        function goes on with its other parts."""
        try:
            yield
        except SolverFailure:
            pass  # already in self.errors
        except Exception as e:  # noqa: BLE001 - recorded, never a traceback
            self.errors.append("%s: %s: %s" % (name, type(e).__name__, e))

    # -- result
    def checks(self):
        out = []
        for key, t in self.targets.items():
            v = self.measured.get(key)
            out.append({"key": key, "value": _num(v), "target": t.text(),
                        "pass": bool(t.check(v)),
                        "report_only": t.op == "report"})
        return out

    def result(self):
        checks = self.checks()
        passed = bool(checks) and all(c["pass"] for c in checks) and \
            not self.errors
        wall = sum(r.wall_seconds for r in self.runs if r.returncode is not
                   None and r.returncode != -1)
        p = self.primary
        res = {
            "case": self.case,
            "solver": (p.summary.get("solver") if p and p.summary else None) or "MPM",
            "mode": "quick" if self.quick else "full",
            "resolution": self.resolution,
            "wall_seconds": round(wall, 3),
            "steps": p.steps if p else None,
            "points": p.points if p else None,
            "measured": self.measured,
            "reference": self.reference,
            "targets": {k: t.as_dict() for k, t in self.targets.items()},
            "tolerance": {k: t.text() for k, t in self.targets.items()},
            "pass": passed,
            "checks": checks,
            "date": datetime.datetime.now(datetime.timezone.utc)
            .replace(microsecond=0).isoformat(),
        }
        if self.errors:
            res["errors"] = self.errors
            res["message"] = "; ".join(self.errors)
        if self.details:
            res["details"] = self.details
        res["runs"] = [r.record() for r in self.runs]
        return jsonable(res)


def write_json(path, obj):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(jsonable(obj), f, indent=1)
        f.write("\n")
    os.replace(tmp, path)


def fmt(v):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if v == 0:
            return "0"
        if abs(v) >= 1e4 or abs(v) < 1e-3:
            return "%.3e" % v
        return "%.5g" % v
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(fmt(x) for x in v) + "]"
    return str(v)


# --------------------------------------------------------------------------
# small numerical helpers used by several cases


def zero_crossings(t, v, min_separation=0.0):
    """Times where v changes sign, by linear interpolation (exact zeros
    count once). Crossings closer than min_separation to the previous one
    (noise around a zero) are merged into their mean."""
    t = np.asarray(t, float)
    v = np.asarray(v, float)
    ok = np.isfinite(t) & np.isfinite(v)
    t, v = t[ok], v[ok]
    out = []
    for i in range(len(v) - 1):
        a, b = v[i], v[i + 1]
        if a == 0.0:
            if i == 0 or v[i - 1] * b < 0:
                # a zero sample between opposite signs (or at the start)
                if i > 0:
                    out.append(t[i])
            continue
        if a * b < 0:
            out.append(t[i] - a * (t[i + 1] - t[i]) / (b - a))
    if min_separation > 0 and out:
        groups = [[out[0]]]
        for c in out[1:]:
            if c - groups[-1][-1] < min_separation:
                groups[-1].append(c)
            else:
                groups.append([c])
        out = [float(np.mean(gr)) for gr in groups]
    return np.array(out)


def loglog_slope(h, err):
    """Least-squares slope of log(err) against log(h)."""
    h = np.asarray(h, float)
    err = np.asarray(err, float)
    ok = np.isfinite(h) & np.isfinite(err) & (h > 0) & (err > 0)
    if ok.sum() < 2:
        return None
    return float(np.polyfit(np.log(h[ok]), np.log(err[ok]), 1)[0])
