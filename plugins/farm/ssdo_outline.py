#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""ssdo over a frame sequence as an OpenCue job: one Shell layer, one task per chunk.

    ssdo_outline.py IN_PATTERN OUT_PATTERN --frames 1001-1100 [--chunk 10]
                    [--extra-args '--radius 0.5 -d half'] [--show abc --shot sh010]
                    [--cores 4 --memory 6g] [--launch]

Without --launch it prints the job's XML spec (OpenCue's job specification, as Cuebot
takes it) and needs no Cuebot; with --launch it submits the job through pyoutline (the
Cuebot from OpenCue's usual config, or --server HOST). Each task runs the same chunk
script as the Open Job Description template beside it (openjd/template.yaml, read from
there so both engines run one script): it removes the temp files a killed run of its
frames left, then runs

    ssdo IN_PATTERN -o OUT_PATTERN --frames #FRAMESPEC# --skip-existing EXTRA...

with ssdo found on the render node's PATH. #FRAMESPEC# is Cuebot's token for the frames
of the task's chunk (1001-1010, or 1001-1019x2 for a stepped range), which ssdo's --frames
takes as it is. The frame range uses OpenCue's (and ssdo's) syntax: 1-100, 1-100x2, 1,5,9.
"""
import argparse
import os
import shlex
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
TEMPLATE = os.path.join(HERE, "openjd", "template.yaml")


def chunk_script():
    """The text of the template's embedded chunk script (one script for both engines)."""
    import yaml  # PyYAML: a dependency of pyoutline's opencue-pycue
    with open(TEMPLATE, encoding="utf-8") as f:
        template = yaml.safe_load(f)
    for step in template["steps"]:
        for embedded in step["script"].get("embeddedFiles", []):
            if embedded["name"] == "Chunk":
                return embedded["data"]
    raise RuntimeError(f"{TEMPLATE}: no embedded file named Chunk")


def chunk_command(input_pattern, output_pattern, extra_args):
    """The task's shell command; RQD replaces #FRAMESPEC# with the chunk's frames."""
    words = ["bash", "-c", chunk_script(), "ssdo-chunk", input_pattern, output_pattern,
             "#FRAMESPEC#", extra_args]
    return " ".join(w if w == "#FRAMESPEC#" else shlex.quote(w) for w in words)


def build(args):
    # Imported here so that --help works without pyoutline (and PyYAML) installed.
    from outline import Outline
    from outline.modules.shell import Shell

    ol = Outline(args.name, shot=args.shot, show=args.show, user=args.user)
    layer = dict(command=chunk_command(os.path.abspath(args.input), os.path.abspath(args.output),
                                       args.extra_args),
                 range=args.frames, chunk=args.chunk, threadable=True)
    if args.cores:
        layer["cores"] = args.cores
    if args.memory:
        layer["memory"] = args.memory
    ol.add_layer(Shell(args.layer, **layer))
    return ol


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("input", help="the AOV frames, a sequence pattern: /shows/abc/sh010/aovs/sh010.#.exr")
    ap.add_argument("output", help="where the results go, a sequence pattern (folder created if missing)")
    ap.add_argument("--frames", required=True, help="frame range, OpenCue/ssdo syntax: 1001-1100, 1-100x2, 1,5,9")
    ap.add_argument("--chunk", type=int, default=10, help="frames per task [10]")
    ap.add_argument("--extra-args", default="", help="more ssdo options, e.g. '--radius 0.5 -d half'")
    ap.add_argument("--name", default="ssdo", help="job name [ssdo]")
    ap.add_argument("--layer", default="ssdo", help="layer name [ssdo]")
    ap.add_argument("--show", default=None, help="OpenCue show [the config's default_show]")
    ap.add_argument("--shot", default=None, help="OpenCue shot [the config's default_shot]")
    ap.add_argument("--user", default=None, help="job owner [the current user]")
    ap.add_argument("--cores", type=float, default=None, help="cores a task books [the service's]")
    ap.add_argument("--memory", default=None, help="memory a task books, e.g. 6g [the service's]")
    ap.add_argument("--server", default=None, help="Cuebot host for --launch [from OpenCue's config]")
    ap.add_argument("--launch", action="store_true", help="submit to Cuebot (default: print the XML spec)")
    args = ap.parse_args(argv)
    if args.chunk < 1:
        ap.error("--chunk must be at least 1")

    if not args.launch:
        # Setting an outline up writes a session folder (~/.opencue/sessions): printing
        # keeps it in a temp folder, removed after. pyoutline reads its config on import.
        with tempfile.TemporaryDirectory(prefix="ssdo_outline_") as sessions:
            os.environ["OUTLINE_OUTLINE_SESSION_DIR"] = sessions
            from outline import cuerun
            launcher = cuerun.OutlineLauncher(build(args), nomail=True)
            sys.stdout.write(launcher.serialize(use_pycuerun=False) + "\n")
        return 0
    from outline import cuerun
    launcher = cuerun.OutlineLauncher(build(args), nomail=True)
    if args.server:
        launcher.set_flag("server", args.server)
    for job in launcher.launch(use_pycuerun=False):
        print(f"ssdo_outline: submitted {job.name()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
