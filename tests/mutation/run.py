#!/usr/bin/env python3
"""The mutation campaign (tests/mutation/README.md): applies each mutant of mutants.txt, one
at a time, to a scratch copy of the tree, builds only the test targets and runs the tests.
A mutant is caught when a test fails (or the build fails: reported apart), survived when
every test passes, not applicable when its snippet is not in its file (the code moved on:
update the mutant), equivalent when mutants.txt argues so (still built and run, to check).

    tests/mutation/run.py [--dir DIR] [--only ID,ID] [--list] [--no-baseline]

DIR (default: $MUTATION_DIR or <repo>/build/mutation) holds the copy (src/), its build
(src/build/) and the report (report.md, results.tsv). Builds go through ccache and `nice`.
Exit 0 when no mutant survived, 1 otherwise.
"""
import argparse, os, re, shutil, subprocess, sys, time

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TARGETS = ["ssdo_tests", "ssdo_hardcases", "ssdo_cli"]


def parse(path):
    """Blocks separated by blank lines; `key: value` lines; `find:`/`repl:` may repeat a
    continuation line starting with `|` (a newline)."""
    mutants, cur, last = [], {}, None
    for raw in open(path, encoding="utf-8"):
        line = raw.rstrip("\n")
        if line.startswith("#"):
            continue
        if not line.strip():
            if cur:
                mutants.append(cur)
            cur, last = {}, None
            continue
        if line.startswith("|") and last:
            cur[last] += "\n" + line[1:]
            continue
        key, _, val = line.partition(":")
        key = key.strip()
        val = val[1:] if val.startswith(" ") else val
        cur[key] = val
        last = key
    if cur:
        mutants.append(cur)
    for m in mutants:
        for k in ("id", "file", "find", "repl"):
            if k not in m:
                sys.exit(f"mutants.txt: a mutant without '{k}': {m}")
    ids = [m["id"] for m in mutants]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        sys.exit(f"mutants.txt: duplicate ids {sorted(dup)}")
    return mutants


def sh(cmd, cwd=None, log=None, env=None, timeout=None):
    with open(log, "a") if log else open(os.devnull, "w") as out:
        out.write("$ " + " ".join(cmd) + "\n")
        out.flush()
        try:
            return subprocess.run(cmd, cwd=cwd, stdout=out, stderr=subprocess.STDOUT, env=env, timeout=timeout).returncode
        except subprocess.TimeoutExpired:
            out.write("timeout\n")
            return 124


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", default=os.environ.get("MUTATION_DIR", os.path.join(REPO, "build", "mutation")))
    ap.add_argument("--only", default="")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--no-baseline", action="store_true", help="skip the unmutated tree's test run")
    ap.add_argument("--mutants", default=os.path.join(REPO, "tests", "mutation", "mutants.txt"))
    args = ap.parse_args()
    mutants = parse(args.mutants)
    if args.only:
        want = set(args.only.split(","))
        mutants = [m for m in mutants if m["id"] in want]
    if args.list:
        for m in mutants:
            print(m["id"], m["file"], sep="\t")
        return 0

    d = os.path.abspath(args.dir)
    # The build inside the copy, as build/ is inside the tree: the same relative paths, so
    # ccache (CCACHE_BASEDIR) serves the unmutated files from the developers' builds.
    src = os.path.join(d, "src")
    bld = os.path.join(src, "build")
    logs = os.path.join(d, "logs")
    os.makedirs(logs, exist_ok=True)
    # The scratch copy: the working tree as it is (tracked files), never the tree itself.
    files = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout.split(b"\0")
    for f in files:
        if not f:
            continue
        rel = f.decode()
        a, b = os.path.join(REPO, rel), os.path.join(src, rel)
        if not os.path.isfile(a):
            continue
        if os.path.exists(b) and open(a, "rb").read() == open(b, "rb").read():
            continue  # unchanged: keep its mtime (no rebuild)
        os.makedirs(os.path.dirname(b), exist_ok=True)
        shutil.copyfile(a, b)
        shutil.copymode(a, b)
    # The mutated files again, with a new mtime: an earlier run interrupted mid-mutant may
    # have left their objects built from a mutant.
    for rel in sorted({m["file"] for m in mutants}):
        a, b = os.path.join(REPO, rel), os.path.join(src, rel)
        if os.path.isfile(a):
            shutil.copyfile(a, b)
            now = time.time()
            os.utime(b, (now, now))
    env = dict(os.environ)
    env.setdefault("CCACHE_DIR", "/work/.ccache")
    env.setdefault("CCACHE_BASEDIR", "/work")
    env.setdefault("CCACHE_NOHASHDIR", "1")
    jobs = env.get("MUTATION_JOBS", "2")
    nice = ["nice", "-n", env.get("MUTATION_NICE", "10")]
    setup_log = os.path.join(logs, "setup.log")
    if sh(nice + ["cmake", "-S", src, "-B", bld, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                  "-DCMAKE_CXX_COMPILER_LAUNCHER=ccache", "-DSSDO_BUILD_PLUGINS=OFF"], log=setup_log, env=env) != 0:
        sys.exit(f"configure failed: {setup_log}")
    build = nice + ["cmake", "--build", bld, "-j", jobs, "--target"] + TARGETS
    if sh(build, log=setup_log, env=env) != 0:
        sys.exit(f"the unmutated tree does not build: {setup_log}")

    def run_tests(log, hint):
        """0: every test passed; else the first failing step's code. The hinted tests
        first (fail fast), then the whole suite only if they all pass."""
        t = os.path.join(bld, "tests")
        steps = []
        if hint:
            steps.append(["ctest", "--test-dir", bld, "-R", hint, "--stop-on-failure", "--timeout", "600", "-j", jobs])
        steps += [
            [os.path.join(t, "ssdo_tests"), "--gtest_fail_fast", "--gtest_brief=1"],
            [os.path.join(t, "hardcases", "ssdo_hardcases"), "--gtest_fail_fast", "--gtest_brief=1"],
            ["ctest", "--test-dir", bld, "-R", r"^cli\.", "-E", "killed_run", "--stop-on-failure", "--timeout", "300",
             "-j", jobs],
        ]
        for s in steps:
            if s[0] == "ctest" and "-R" in s:
                # ctest passes when no test matches: a hint that names nothing must not count.
                listed = subprocess.run(["ctest", "--test-dir", bld, "-N", "-R", s[s.index("-R") + 1]],
                                        capture_output=True, text=True).stdout
                if "Total Tests: 0" in listed:
                    open(log, "a").write(f"no test matches {s[s.index('-R') + 1]}\n")
                    continue
            rc = sh(nice + s, cwd=t, log=log, env=env, timeout=3600)
            if rc != 0:
                return rc, " ".join(s[:2] if s[0] != "ctest" else s[:5])
        return 0, ""

    if not args.no_baseline:
        # The unmutated tree must pass, or every verdict below would be "caught".
        base_log = os.path.join(logs, "baseline.log")
        open(base_log, "w").close()
        rc, how = run_tests(base_log, "")
        if rc != 0:
            sys.exit(f"the unmutated tree fails its tests ({how}): {base_log}")
        print("baseline: every test passes", flush=True)

    rows = []
    for m in mutants:
        mid, rel = m["id"], m["file"]
        path = os.path.join(src, rel)
        orig_path = os.path.join(REPO, rel)
        log = os.path.join(logs, mid + ".log")
        open(log, "w").close()
        t0 = time.time()
        if not os.path.isfile(orig_path):
            rows.append((mid, "not applicable", f"{rel} is gone", 0))
            continue
        text = open(orig_path, encoding="utf-8").read()
        n = text.count(m["find"])
        if n != 1:
            rows.append((mid, "not applicable", f"snippet found {n} times in {rel}", 0))
            print(f"{mid}: not applicable ({n} matches)", flush=True)
            continue
        try:
            open(path, "w", encoding="utf-8").write(text.replace(m["find"], m["repl"]))
            rc = sh(build, log=log, env=env)
            if rc != 0:
                verdict, how = "caught (build)", "does not compile"
            else:
                rc, how = run_tests(log, m.get("tests", ""))
                verdict = "caught" if rc != 0 else "survived"
                if rc < 0 or rc >= 128:
                    how += f" (signal / code {rc})"
        finally:
            # Restored with a new mtime (copy2 would keep the original's, older than the
            # mutant's object file: the build would not notice, and the mutant would stay
            # in every later run).
            shutil.copyfile(orig_path, path)
            now = time.time()
            os.utime(path, (now, now))
        if verdict == "survived" and "equivalent" in m:
            verdict = "equivalent"
            how = "argued below"
        dt = time.time() - t0
        rows.append((mid, verdict, how, dt))
        print(f"{mid}: {verdict} ({how}) {dt:.0f}s", flush=True)
        write_report(d, mutants, rows)
    # Leave the copy's build unmutated.
    sh(build, log=setup_log, env=env)
    write_report(d, mutants, rows)
    counts = {}
    for r in rows:
        k = r[1].split(" ")[0] if r[1].startswith("caught") else r[1]
        counts[k] = counts.get(k, 0) + 1
    print("summary:", ", ".join(f"{v} {k}" for k, v in sorted(counts.items())), f"of {len(rows)}")
    print("report:", os.path.join(d, "report.md"))
    return 1 if counts.get("survived", 0) else 0


def write_report(d, mutants, rows):
    by = {m["id"]: m for m in mutants}
    with open(os.path.join(d, "results.tsv"), "w") as f:
        for r in rows:
            f.write("\t".join([r[0], r[1], r[2], f"{r[3]:.0f}"]) + "\n")
    with open(os.path.join(d, "report.md"), "w") as f:
        f.write("| mutant | file | verdict | first failing step | s |\n|---|---|---|---|---|\n")
        for mid, v, how, dt in rows:
            cell = how.replace("|", "\\|")  # a regex's alternatives, not table columns
            f.write(f"| {mid} | {by[mid]['file']} | {v} | {cell} | {dt:.0f} |\n")
        eq = [mid for mid, v, _, _ in rows if v == "equivalent"]
        if eq:
            f.write("\n## Equivalent mutants\n\n")
            for mid in eq:
                f.write(f"- **{mid}** ({by[mid].get('why', '')}): {by[mid]['equivalent']}\n")


if __name__ == "__main__":
    sys.exit(main())
