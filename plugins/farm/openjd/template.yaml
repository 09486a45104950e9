# ssdo over a frame sequence, one task per chunk of frames (Open Job Description).
# This folder is a job bundle: `deadline bundle submit plugins/farm/openjd -p ...` sends it
# to AWS Deadline Cloud, `openjd run plugins/farm/openjd/template.yaml -p ...` runs it here
# (docs/farm.md). Each task runs
#   ssdo INPUT -o OUTPUT --frames FIRST-LAST --skip-existing EXTRA...
# with `ssdo` found on the worker's PATH. A frame that fails fails its task (ssdo exits 1);
# the task's other frames are still written. A retried task first removes the temp files a
# killed run of the same frames left, then writes only the frames that are missing.
specificationVersion: jobtemplate-2023-09
extensions: [TASK_CHUNKING]
name: ssdo
description: >
  Screen-space directional occlusion (ssdo) over a sequence of multi-layer EXR AOV frames,
  in chunks of contiguous frames.
parameterDefinitions:
- name: InputPattern
  type: PATH
  objectType: FILE
  description: >
    The AOV frames: a sequence pattern as ssdo takes it, the frame number as '#'
    (4 digits), '@' (one digit each) or '%04d'. E.g. /shows/abc/sh010/aovs/sh010.#.exr
- name: OutputPattern
  type: PATH
  objectType: FILE
  description: >
    Where the results go, the same kind of pattern. Its folder is created if missing.
    E.g. /shows/abc/sh010/ssdo/sh010.#.exr
- name: Frames
  type: STRING
  minLength: 1
  description: >
    The frames: ranges and single frames, comma-separated (1001-1100 or 1001,1005,1010-1020).
    Every other frame is 1001-1100:2 here (ssdo's own --frames spells it 1001-1100x2).
- name: ChunkSize
  type: INT
  minValue: 1
  default: 10
  description: Frames per task.
- name: ExtraArgs
  type: STRING
  default: ""
  description: >
    More ssdo options, e.g. '--radius 0.5 -d half --threads 8'. Split into words like a
    shell does (quotes group, nothing is expanded or run). May be empty.
steps:
- name: ssdo
  # The chunk script is bash and looks in /proc: Linux workers only.
  hostRequirements:
    attributes:
    - name: attr.worker.os.family
      anyOf: [linux]
  parameterSpace:
    taskParameterDefinitions:
    - name: Frame
      type: CHUNK[INT]
      range: "{{Param.Frames}}"
      chunks:
        defaultTaskCount: "{{Param.ChunkSize}}"
        rangeConstraint: CONTIGUOUS
  script:
    actions:
      onRun:
        command: bash
        args:
        - "{{Task.File.Chunk}}"
        - "{{Param.InputPattern}}"
        - "{{Param.OutputPattern}}"
        - "{{Task.Param.Frame}}"
        - "{{Param.ExtraArgs}}"
    embeddedFiles:
    - name: Chunk
      type: TEXT
      filename: ssdo-chunk.sh
      data: |
        # ssdo-chunk.sh INPUT OUTPUT FRAMES EXTRA_ARGS: one task of the ssdo job.
        set -u
        in=$1 out=$2 frames=$3 extra=$4
        say() { echo "ssdo-chunk: $*" >&2; }
        command -v ssdo >/dev/null || { say "ssdo is not on PATH ($PATH)"; exit 2; }

        # EXTRA_ARGS into words, quotes honoured, nothing expanded or run (xargs only splits).
        args=()
        if [[ $extra == *[![:space:]]* ]]; then
          words=$(printf '%s' "$extra" | xargs printf '%s\n') || { say "cannot split ExtraArgs: $extra"; exit 2; }
          mapfile -t args <<<"$words"
        fi

        # A run killed mid-frame leaves its hidden temp file (.NAME.tmp-PID-N.EXT) beside the
        # output. Remove those of this task's frames whose writer is no longer running here.
        dec() { local v=$1 s=; [[ $v == -* ]] && s=- v=${v#-}; echo $(( ${s}10#$v )); }
        in_frames() {  # is $1 in $frames (1-10, 1-9x2, 12, comma-separated)?
          local f=$1 item a b st lo hi items
          IFS=, read -ra items <<<"$frames"
          for item in "${items[@]}"; do
            [[ $item =~ ^(-?[0-9]+)(-(-?[0-9]+)(x([0-9]+))?)?$ ]] || continue
            a=$(dec "${BASH_REMATCH[1]}") b=${BASH_REMATCH[3]} st=${BASH_REMATCH[5]:-1}
            b=$(dec "${b:-$a}") st=$(dec "$st")
            lo=$(( a < b ? a : b )); hi=$(( a < b ? b : a ))
            (( f >= lo && f <= hi && (f - a) % st == 0 )) && return 0
          done
          return 1
        }
        dir=$(dirname -- "$out") base=$(basename -- "$out")
        if [[ $base =~ %0?[0-9]*d ]] || [[ $base =~ [#@]+ ]]; then
          tok=${BASH_REMATCH[0]}
          pre=${base%%"$tok"*} suf=${base#*"$tok"}
          if [[ $suf == *.* ]]; then
            ext=.${suf##*.} sstem=${suf%.*}
            shopt -s nullglob
            for t in "$dir/.$pre"*"$sstem.tmp-"*"$ext"; do
              rest=${t##*/}
              rest=${rest#".$pre"}
              num=${rest%%"$sstem.tmp-"*} pid=${rest#*"$sstem.tmp-"}
              pid=${pid%%-*}
              [[ $num =~ ^-?[0-9]+$ && $pid =~ ^[0-9]+$ ]] || continue
              in_frames "$(dec "$num")" || continue
              [[ -d /proc/$pid ]] && continue
              rm -f -- "$t" && say "removed $t, left by a killed run"
            done
            shopt -u nullglob
          fi
        fi

        mkdir -p -- "$dir" || { say "cannot create the output folder $dir"; exit 1; }
        echo "ssdo-chunk: ssdo $in -o $out --frames $frames --skip-existing ${args[*]}"
        exec ssdo "$in" -o "$out" --frames "$frames" --skip-existing "${args[@]}"
