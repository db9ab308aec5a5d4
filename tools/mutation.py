#!/usr/bin/env python3
"""The mutation campaign (docs/mutation.md).

Applies each mutant of tools/mutants.txt, one at a time, to a scratch copy of the
source tree, rebuilds the unit and property tests (and the hrcplan binary the
golden runs call) incrementally, runs them with a time bound and prints a table
and the score: killed / (mutants - equivalent - stillborn).

    tools/mutation.py                     every mutant
    tools/mutation.py --only ID ...       some
    tools/mutation.py --sample 5          5 mutants chosen by --seed (default: today, YYYYMMDD)
    tools/mutation.py --check             only check that every snippet occurs exactly once

A mutant that makes a test fail, crash or time out is killed; one that does not
compile is stillborn (reported, left out of the score). Exit status: 0 when every
non-equivalent mutant run was killed, 1 when one survived, 2 on a bad mutant list
or a broken pristine build.
"""
import argparse
import datetime
import hashlib
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LIST = os.path.join(ROOT, "tools", "mutants.txt")

# Tests left out of each mutant's run, to keep it near a minute on a 2-core VM:
# slow ones about something else than the scheduler core (MQTT, packaging, the
# fuzz corpus, the HTML report, source conventions, hostile input, parsing,
# printing, the journal format, the static lint) and, among the properties, the
# job builder's, the Z3 encodings' and the verifier's storage reductions. The
# golden tests and golden runs, the scheduler, replay, verify and CLI tests stay.
UNIT_FILTER = "-" + ":".join([
    "Mqtt*", "*Spin*", "Package*", "FuzzCorpus*", "Browser*", "Conventions*", "Report*", "Hostile*",
    "Parse*", "ParserEdges*", "Print*", "Journal*", "JournalFormat*", "CheckLint*",
])
PROPERTY_FILTER = "-" + ":".join(["JobProperties*", "Z3Encoding*", "Reductions*"])
# A mutant of the verifier (verify/) is judged by every test that could see it
# (issue 24): the SPIN and model tests too, and the reductions' properties.
VERIFIER_UNIT_FILTER = "-" + ":".join([
    "Mqtt*", "Package*", "FuzzCorpus*", "Browser*", "Conventions*", "Report*", "Hostile*",
    "Parse*", "ParserEdges*", "Print*", "Journal*", "JournalFormat*",
])
VERIFIER_PROPERTY_FILTER = "-" + ":".join(["JobProperties*"])
MODEL_RC_PARAMS = "max_success=60"
SUITES = ("unit", "property", "model")
RC_PARAMS = "max_success=300"
TIME_BOUND = 240  # seconds per test executable and mutant


class ListError(Exception):
    pass


def parse_list(path):
    mutants, cur, section = [], None, None
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    for n, line in enumerate(lines, 1):
        if line.startswith("== "):
            cur = {"id": line[3:].strip(), "line": n, "original": [], "replacement": []}
            mutants.append(cur)
            section = "head"
            continue
        if cur is None or (section == "head" and (line.startswith("#") or not line.strip())):
            continue
        if line == "--- original":
            section = "original"
        elif line == "--- replacement":
            section = "replacement"
        elif section == "head":
            m = re.match(r"(\w+):\s*(.*)$", line)
            if not m:
                raise ListError(f"{path}:{n}: expected 'key: value', found {line!r}")
            cur[m.group(1)] = m.group(2)
        else:
            cur[section].append(line)
    ids = set()
    for m in mutants:
        m["suites"] = [x.strip() for x in m.get("suites", "").split(",") if x.strip()] or (
            list(SUITES) if is_verifier(m) else ["unit", "property"])
        if set(m["suites"]) - set(SUITES):
            raise ListError(f"{path}:{m['line']}: mutant {m.get('id')}: suites take {', '.join(SUITES)}")
        m["caught_by"] = [x.strip() for x in m.get("caught_by", "").split(",") if x.strip()]
        for key in ("file", "rule"):
            if key not in m:
                raise ListError(f"{path}:{m['line']}: mutant {m['id']} has no {key}")
        if m["id"] in ids:
            raise ListError(f"{path}:{m['line']}: duplicate mutant id {m['id']}")
        ids.add(m["id"])
        for key in ("original", "replacement"):
            while m[key] and not m[key][-1].strip():
                m[key].pop()
            m[key] = "\n".join(m[key])
        if not m["original"]:
            raise ListError(f"{path}:{m['line']}: mutant {m['id']} has no original snippet")
        if m["original"] == m["replacement"]:
            raise ListError(f"{path}:{m['line']}: mutant {m['id']} changes nothing")
    return mutants


def is_verifier(m):
    return m.get("file", "").startswith("verify/")


def check_doc_claims(mutants, root):
    """Every mutant the docs cite (`mutant ID in tools/mutants.txt`) is in the list
    and names the test that catches it (caught_by), so that the campaign checks
    the docs' claims about which test catches which bug (issue 32)."""
    by_id = {m["id"]: m for m in mutants}
    errors = []
    docs = os.path.join(root, "docs")
    for name in sorted(os.listdir(docs)):
        if not name.endswith(".md"):
            continue
        with open(os.path.join(docs, name), encoding="utf-8") as f:
            text = f.read()
        for mid in re.findall(r"mutant\s+`([A-Za-z0-9_-]+)`", text):
            if mid not in by_id:
                errors.append(f"docs/{name} cites mutant {mid}, which tools/mutants.txt does not have")
            elif not by_id[mid]["caught_by"]:
                errors.append(f"docs/{name} cites mutant {mid}, which names no caught_by test")
    if errors:
        raise ListError("the docs' claims do not fit the mutant list:\n  " + "\n  ".join(errors))


def snippet_spans(text, snippet):
    """Where `snippet` occurs in `text`, up to whitespace: every run of blanks and
    newlines may differ, and whitespace may appear or vanish between any two
    characters, so that reformatting a file (clang-format) does not break the list.
    Returns the (start, end) spans of the non-overlapping matches."""
    chars = [c for c in snippet if not c.isspace()]
    if not chars:
        return []
    pattern = r"\s*".join(re.escape(c) for c in chars)
    return [(m.start(), m.end()) for m in re.finditer(pattern, text)]


def mutate(text, m):
    """`text` with the mutant's original snippet replaced, or None when the
    snippet does not occur exactly once."""
    spans = snippet_spans(text, m["original"])
    if len(spans) != 1:
        return None
    (start, end), = spans
    return text[:start] + m["replacement"] + text[end:]


def check_snippets(mutants, root):
    errors = []
    for m in mutants:
        p = os.path.join(root, m["file"])
        if not os.path.exists(p):
            errors.append(f"{m['id']}: no file {m['file']}")
            continue
        with open(p, encoding="utf-8") as f:
            count = len(snippet_spans(f.read(), m["original"]))
        if count != 1:
            errors.append(f"{m['id']}: its original snippet occurs {count} times in {m['file']} (must be once)")
    if errors:
        raise ListError("the mutant list does not fit the sources:\n  " + "\n  ".join(errors))


def ignore(dirpath, names):
    skip = {".git", "node_modules", "__pycache__"}
    out = [n for n in names if n in skip or n.startswith("build")]
    return out


def sync_tree(src, dst):
    """Copy src to dst (no build dirs), rewriting only the files that differ so that
    an existing scratch build stays incremental."""
    for dirpath, dirnames, filenames in os.walk(src):
        dirnames[:] = [d for d in dirnames if d not in ignore(dirpath, dirnames)]
        rel = os.path.relpath(dirpath, src)
        target = os.path.join(dst, rel)
        os.makedirs(target, exist_ok=True)
        for name in filenames:
            a, b = os.path.join(dirpath, name), os.path.join(target, name)
            if os.path.islink(a):
                continue
            if os.path.exists(b):
                with open(a, "rb") as fa, open(b, "rb") as fb:
                    if fa.read() == fb.read():
                        continue
            shutil.copy2(a, b)


def run(cmd, cwd=None, env=None, timeout=None, log=None):
    p = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True, errors="replace", start_new_session=True)
    try:
        out, _ = p.communicate(timeout=timeout)
        return p.returncode, out, False
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, _ = p.communicate()
        return None, out, True


class Campaign:
    def __init__(self, args):
        self.args = args
        self.scratch = args.workdir or os.path.join(tempfile.gettempdir(), "hrcplan-mutation")
        self.src = os.path.join(self.scratch, "src")
        self.build = os.path.join(self.scratch, "build")

    def prepare(self):
        os.makedirs(self.src, exist_ok=True)
        sync_tree(ROOT, self.src)
        if not os.path.exists(os.path.join(self.build, "build.ninja")):
            rc, out, _ = run(["nice", "-n", "10", "cmake", "-S", self.src, "-B", self.build, "-G", "Ninja",
                              "-DCMAKE_BUILD_TYPE=Release", "-DHRCPLAN_BUILD_TESTS=ON",
                              "-DHRCPLAN_BUILD_BENCHMARKS=OFF"])
            if rc != 0:
                print(out)
                raise SystemExit("mutation: configuring the scratch build failed")
        ok, out = self.build_tests(self.args.suites)
        if not ok:
            print(out[-5000:])
            raise SystemExit("mutation: the pristine scratch tree does not build")

    def build_tests(self, suites=("unit", "property")):
        targets = ["unit_tests", "property_tests", "hrcplan"] + (["model_tests"] if "model" in suites else [])
        rc, out, _ = run(["nice", "-n", "10", "cmake", "--build", self.build, f"-j{self.args.jobs}", "--target"]
                         + targets)
        return rc == 0, out

    def executables(self):
        tests_dir = os.path.join(self.build, "tests")
        return {"unit": os.path.join(tests_dir, "unit_tests"), "property": os.path.join(tests_dir, "property_tests"),
                "model": os.path.join(tests_dir, "model_tests")}

    def claim_holds(self, m):
        """The tests the mutant names in caught_by, alone: does one of them fail?"""
        tests_dir = os.path.join(self.build, "tests")
        for name in m["caught_by"]:
            for suite, exe in self.executables().items():
                if suite not in m["suites"] or not os.path.exists(exe):
                    continue
                rc, out, _ = run([exe, "--gtest_list_tests", f"--gtest_filter={name}"], cwd=tests_dir)
                if rc != 0 or "." not in out.replace("Running main() from", ""):
                    continue
                env = dict(os.environ, RC_PARAMS=self.args.rc_params)
                rc, out, timed_out = run(["nice", "-n", "10", exe, f"--gtest_filter={name}", "--gtest_brief=1"],
                                         cwd=tests_dir, env=env, timeout=self.args.time_bound)
                if timed_out or rc != 0:
                    return True
        return False

    def tests(self, m):
        """The mutant's executables at once; the first failure kills the others.
        Returns (killed, what)."""
        tests_dir = os.path.join(self.build, "tests")
        verifier = is_verifier(m)
        exe = self.executables()
        cmds = {
            "property": [exe["property"], f"--gtest_filter={VERIFIER_PROPERTY_FILTER if verifier else PROPERTY_FILTER}",
                         "--gtest_fail_fast", "--gtest_brief=1"],
            "unit": [exe["unit"], f"--gtest_filter={VERIFIER_UNIT_FILTER if verifier else UNIT_FILTER}",
                     "--gtest_fail_fast", "--gtest_brief=1"],
            "model": [exe["model"], "--gtest_fail_fast", "--gtest_brief=1"],
        }
        suites = [k for k in m["suites"] if k in self.args.suites]
        cmds = {k: v for k, v in cmds.items() if k in suites}
        procs = {}
        logs = {}
        for k, c in cmds.items():
            logs[k] = tempfile.TemporaryFile(mode="w+", errors="replace")
            env = dict(os.environ, RC_PARAMS=MODEL_RC_PARAMS if k == "model" else self.args.rc_params)
            procs[k] = subprocess.Popen(["nice", "-n", "10"] + c, cwd=tests_dir, env=env, stdout=logs[k],
                                        stderr=subprocess.STDOUT, text=True, start_new_session=True)
        start = time.time()
        verdict = None
        while procs and verdict is None:
            time.sleep(0.2)
            for k in list(procs):
                rc = procs[k].poll()
                if rc is None:
                    continue
                del procs[k]
                if rc != 0:
                    logs[k].seek(0)
                    text = logs[k].read()
                    failed = re.findall(r"^\[  FAILED  \] (\S+)", text, re.M)
                    if failed:
                        verdict = failed[0]
                    elif rc < 0:
                        verdict = f"{k}: crashed ({signal.Signals(-rc).name})"
                    else:
                        verdict = f"{k}: exit {rc}"
                    break
            if verdict is None and time.time() - start > self.args.time_bound:
                verdict = "timeout (%ds)" % self.args.time_bound
        for p in procs.values():
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()
        for f in logs.values():
            f.close()
        return verdict is not None, verdict or ""

    def one(self, m):
        path = os.path.join(self.src, m["file"])
        with open(os.path.join(ROOT, m["file"]), encoding="utf-8") as f:
            pristine = f.read()
        mutated = mutate(pristine, m)
        if mutated is None:
            raise ListError(f"{m['id']}: snippet does not occur exactly once in {m['file']}")
        t0 = time.time()
        try:
            with open(path, "w", encoding="utf-8") as f:
                f.write(mutated)
            ok, out = self.build_tests(m["suites"])
            if not ok:
                err = [l for l in out.split("\n") if "error" in l]
                return "stillborn", (err[0] if err else out[-300:]).strip()[:160], time.time() - t0
            if m["caught_by"] and not self.claim_holds(m):
                # the docs (or the list) say these tests catch it: a claim that broke
                return "survived", "not by its caught_by: " + ", ".join(m["caught_by"]), time.time() - t0
            if m["caught_by"]:
                return "killed", m["caught_by"][0] + " (caught_by)", time.time() - t0
            killed, what = self.tests(m)
            return ("killed" if killed else "survived"), what, time.time() - t0
        finally:
            with open(path, "w", encoding="utf-8") as f:
                f.write(pristine)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="+", metavar="ID")
    ap.add_argument("--sample", type=int, metavar="N", help="N mutants, not equivalent ones, chosen by --seed")
    ap.add_argument("--seed", default=datetime.date.today().strftime("%Y%m%d"))
    ap.add_argument("--jobs", type=int, default=2, help="build jobs (default 2)")
    ap.add_argument("--workdir", help="the scratch directory (default $TMPDIR/hrcplan-mutation; kept between runs)")
    ap.add_argument("--rc-params", default=RC_PARAMS)
    ap.add_argument("--time-bound", type=int, default=TIME_BOUND)
    ap.add_argument("--include-equivalent", action="store_true", help="also run the mutants listed as equivalent")
    ap.add_argument("--suites", default="unit,property,model",
                    help="which test executables may judge a mutant (default unit,property,model); each "
                         "mutant's own list (its suites: line, else unit,property and, for verify/, model) "
                         "is cut to these")
    ap.add_argument("--check", action="store_true", help="only check the list against the sources")
    ap.add_argument("--list", action="store_true", help="print the mutants and exit")
    args = ap.parse_args()
    args.suites = [x for x in args.suites.split(",") if x]
    if not args.suites or set(args.suites) - set(SUITES):
        ap.error("--suites takes unit, property, model")
    try:
        mutants = parse_list(LIST)
        check_snippets(mutants, ROOT)
        check_doc_claims(mutants, ROOT)
    except ListError as e:
        print(f"mutation: {e}", file=sys.stderr)
        return 2
    if args.list:
        for m in mutants:
            print(f"{m['id']:44} {m['file']:24} {m['rule']}" + (" [equivalent]" if "equivalent" in m else ""))
        return 0
    if args.check:
        eq = sum("equivalent" in m for m in mutants)
        ver = sum(is_verifier(m) for m in mutants)
        print(f"mutation: {len(mutants)} mutants ({eq} equivalent, {ver} of the verifier), every snippet "
              "occurs once, every mutant the docs cite is listed with its caught_by test")
        return 0
    chosen = mutants
    if args.only:
        unknown = set(args.only) - {m["id"] for m in mutants}
        if unknown:
            print("mutation: unknown mutant(s): " + ", ".join(sorted(unknown)), file=sys.stderr)
            return 2
        chosen = [m for m in mutants if m["id"] in args.only]
    elif args.sample:
        # equivalent mutants and explained survivors are not sampled: CI fails on a
        # sampled survivor, and those are known
        # drawn from both lists: the core's (lib/) and the verifier's (verify/), half each
        pool = [m for m in mutants if "equivalent" not in m and "survives" not in m]
        rng = random.Random(int(hashlib.sha256(str(args.seed).encode()).hexdigest(), 16))
        verifier = [m for m in pool if is_verifier(m)]
        core = [m for m in pool if not is_verifier(m)]
        n_verifier = min(len(verifier), args.sample // 2)
        n_core = min(len(core), args.sample - n_verifier)
        chosen = sorted(rng.sample(core, n_core) + rng.sample(verifier, n_verifier), key=mutants.index)
        print(f"mutation: a sample of {len(chosen)} (seed {args.seed})")
    if not args.include_equivalent and not args.only:
        skipped = [m for m in chosen if "equivalent" in m]
        chosen = [m for m in chosen if "equivalent" not in m]
    else:
        skipped = []
    c = Campaign(args)
    t_start = time.time()
    c.prepare()
    print(f"mutation: scratch tree {c.src}, build {c.build} (ready in {time.time() - t_start:.0f} s)")
    results = []
    width = max(len(m["id"]) for m in mutants)
    for m in chosen:
        result, what, secs = c.one(m)
        if "equivalent" in m:
            result += " (listed equivalent)"
        results.append((m, result, what, secs))
        print(f"  {m['id']:{width}}  {result:9}  {secs:5.0f} s  {what}", flush=True)
    print()
    print(f"| {'mutant':{width}} | result | killed by | rule |")
    print(f"| {'-' * width} | --- | --- | --- |")
    for m, result, what, secs in results:
        note = f" (known: {m['survives']})" if "survives" in m and result == "survived" else ""
        print(f"| {m['id']:{width}} | {result}{note} | {what.replace('|', '/')} | {m['rule']} |")
    for m in skipped:
        print(f"| {m['id']:{width}} | equivalent | - | {m['rule']}: {m['equivalent']} |")
    counted = [r for r in results if "equivalent" not in r[0] and r[1] != "stillborn"]
    killed = sum(r[1] == "killed" for r in counted)
    survived = [r[0]["id"] for r in counted if r[1] == "survived"]
    stillborn = [r[0]["id"] for r in results if r[1] == "stillborn"]
    print()
    score = 100.0 * killed / len(counted) if counted else 100.0
    print(f"mutation: score {killed}/{len(counted)} = {score:.0f}% of the non-equivalent mutants run "
          f"({len(skipped)} equivalent not run, {len(stillborn)} stillborn) in {time.time() - t_start:.0f} s")
    if stillborn:
        print("mutation: stillborn: " + ", ".join(stillborn))
    if survived:
        print("mutation: survived: " + ", ".join(survived))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
