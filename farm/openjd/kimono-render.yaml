# Open Job Description job template: render a driven kimono scene on a farm.
#
#   Prepare   the motion followed, the ratios baked (or in drivers), the render set, every file
#             packed: a .blend that plain Blender renders the same without the add-on, checked
#             with check-farm
#   Render    one task per chunk of frames, plain Blender on the prepared file
#   Assemble  the frames joined into an MP4 and a contact sheet
#
# Check it:   openjd check farm/openjd/kimono-render.yaml
# Run it:     openjd run farm/openjd/kimono-render.yaml --step Assemble --run-dependencies \
#                 -p SceneFile=scene.blend -p MotionKind=bvh -p MotionFile=walk.bvh -p OutputDir=out
# Every parameter reaches the commands as an argument of its own: the step scripts below take
# them as "$1", "$2", ... and never contain a parameter's text, so no value is ever read as
# shell. KimonoCommand and BlenderCommand are words split at white space, each word used as it
# is (no quoting, nothing expanded). The numbers and Resolution are checked before anything runs.
# See docs/farm.md.
specificationVersion: 'jobtemplate-2023-09'
name: 'Kimono render'
parameterDefinitions:
- name: SceneFile
  type: PATH
  objectType: FILE
  dataFlow: IN
  minLength: 1
  maxLength: 4096
  description: The driven scene (.blend) with the garment, its armature and body.
- name: MotionKind
  type: STRING
  allowedValues: [none, bvh, fbx, kinect]
  default: none
  description: The motion the armature follows (none keeps the scene's own animation).
- name: MotionFile
  type: STRING
  default: ''
  maxLength: 4096
  description: The clip or Kinect table (a path the workers see), with MotionKind.
- name: BvhScale
  type: FLOAT
  default: 0
  minValue: 0
  maxValue: 10000
  description: A BVH clip's unit in metres; 0 finds it from the clip's skeleton height.
- name: BoneMap
  type: STRING
  default: ''
  maxLength: 4096
  description: A bone map file (JSON) instead of the presets' detection; empty for none.
- name: FrameStart
  type: INT
  default: 1
  minValue: 0
  maxValue: 1048574
  description: The first frame (Blender's scene frames run 0 to 1048574).
- name: FrameEnd
  type: INT
  default: 48
  minValue: 0
  maxValue: 1048574
  description: The last frame, at least FrameStart (at most 100,000 frames in one job).
- name: ChunkSize
  type: INT
  default: 8
  minValue: 1
  maxValue: 100000
  description: Frames one render task renders.
- name: Engine
  type: STRING
  allowedValues: [CYCLES, EEVEE, WORKBENCH]
  default: CYCLES
- name: Resolution
  type: STRING
  default: 1280x720
  minLength: 3
  maxLength: 11
  description: WIDTHxHEIGHT, each side even (the MP4 needs it) and 4 to 16384 pixels.
- name: Samples
  type: INT
  default: 16
  minValue: 1
  maxValue: 65536
- name: OutputDir
  type: PATH
  objectType: DIRECTORY
  dataFlow: OUT
  minLength: 1
  maxLength: 4096
  description: Where prepared.blend, frames/, render.mp4 and contact_sheet.png go.
- name: KimonoCommand
  type: STRING
  default: blender -c kimono
  minLength: 1
  maxLength: 4096
  description: >-
    How a worker runs the add-on's command line (where the extension is installed): words
    separated by spaces, the first the program; no quoting, nothing in it is expanded.
- name: BlenderCommand
  type: STRING
  default: blender
  minLength: 1
  maxLength: 4096
  description: >-
    How a worker runs Blender; the prepared file needs no add-on. Words separated by spaces, the
    first the program; no quoting, nothing in it is expanded.
steps:
- name: Prepare
  script:
    actions:
      onRun:
        command: bash
        args: ['{{Task.File.Run}}', '{{Param.KimonoCommand}}', '{{Param.SceneFile}}', '{{Param.MotionKind}}',
               '{{Param.MotionFile}}', '{{Param.BvhScale}}', '{{Param.BoneMap}}', '{{Param.FrameStart}}',
               '{{Param.FrameEnd}}', '{{Param.Engine}}', '{{Param.Resolution}}', '{{Param.Samples}}',
               '{{Param.OutputDir}}']
    embeddedFiles:
    - name: Run
      type: TEXT
      data: |
        set -euo pipefail
        refuse() { printf '%s\n' "$*" >&2; exit 2; }
        # The parameters, each an argument of its own (see onRun's args): values, never shell.
        kimono_command=$1 scene=$2 motion_kind=$3 motion_file=$4 bvh_scale=$5 bone_map=$6
        frame_start=$7 frame_end=$8 engine=$9 resolution=${10} samples=${11} out=${12}
        # Words split at white space (newlines too), each taken as it is: read expands nothing.
        IFS=$' \t\n' read -r -d '' -a kimono <<< "$kimono_command" || true
        [ "${#kimono[@]}" -gt 0 ] || refuse "KimonoCommand is empty"
        # Checked here too, not only by farm-prepare: an odd side would fail in Assemble, after the
        # render; and a minValue of 0 is not enforced by every Open Job Description runtime.
        for number in "$frame_start" "$frame_end"; do
          [[ $number =~ ^[0-9]{1,7}$ ]] || refuse "FrameStart and FrameEnd must be frame numbers 0 to 1048574, got: $number"
        done
        [[ $resolution =~ ^([0-9]{1,5})x([0-9]{1,5})$ ]] || refuse "Resolution must look like 1280x720, got: $resolution"
        (( 10#${BASH_REMATCH[1]} % 2 == 0 && 10#${BASH_REMATCH[2]} % 2 == 0 )) \
          || refuse "Resolution $resolution: each side must be even (the MP4 of the Assemble step needs it)"
        motion=()
        case $motion_kind in
          none) ;;
          bvh) motion=("--bvh=$motion_file")
               # 0 (any spelling of it): the clip's unit, found from its skeleton's height.
               [[ $bvh_scale =~ ^[+]?0*[.]?0*([eE][-+]?[0-9]+)?$ ]] || motion+=("--bvh-scale=$bvh_scale") ;;
          fbx) motion=("--fbx=$motion_file") ;;
          kinect) motion=("--kinect=$motion_file") ;;
          *) refuse "MotionKind must be none, bvh, fbx or kinect" ;;
        esac
        if [ "$motion_kind" != none ] && [ -z "$motion_file" ]; then refuse "MotionKind $motion_kind needs a MotionFile"; fi
        if [ -n "$bone_map" ]; then motion+=("--bone-map=$bone_map"); fi
        mkdir -p -- "$out"
        # --option=value: a value that begins with "-" stays the option's value.
        "${kimono[@]}" farm-prepare "$scene" "${motion[@]}" --frames="$frame_start:$frame_end" --engine="$engine" \
          --resolution="$resolution" --samples="$samples" --out="$out/prepared.blend" --overwrite
        "${kimono[@]}" check-farm "$out/prepared.blend"
- name: Render
  dependencies:
  - dependsOn: Prepare
  parameterSpace:
    taskParameterDefinitions:
    - name: ChunkStart
      type: INT
      range: '{{Param.FrameStart}}-{{Param.FrameEnd}}:{{Param.ChunkSize}}'
  script:
    actions:
      onRun:
        command: bash
        args: ['{{Task.File.Run}}', '{{Param.BlenderCommand}}', '{{Param.OutputDir}}', '{{Task.Param.ChunkStart}}',
               '{{Param.ChunkSize}}', '{{Param.FrameEnd}}']
    embeddedFiles:
    - name: Run
      type: TEXT
      data: |
        set -euo pipefail
        refuse() { printf '%s\n' "$*" >&2; exit 2; }
        blender_command=$1 out=$2 start=$3 size=$4 frame_end=$5
        IFS=$' \t\n' read -r -d '' -a blender <<< "$blender_command" || true
        [ "${#blender[@]}" -gt 0 ] || refuse "BlenderCommand is empty"
        # Bash's arithmetic would evaluate a name's text as an expression: digits only go in.
        for number in "$start" "$size" "$frame_end"; do
          [[ $number =~ ^[0-9]{1,7}$ ]] || refuse "not a frame number: $number"
        done
        end=$(( 10#$start + 10#$size - 1 ))
        if [ "$end" -gt "$(( 10#$frame_end ))" ]; then end=$(( 10#$frame_end )); fi
        mkdir -p -- "$out/frames"
        "${blender[@]}" -b "$out/prepared.blend" -o "$out/frames/frame_####" -F PNG -x 1 -s "$start" -e "$end" -a
- name: Assemble
  dependencies:
  - dependsOn: Render
  script:
    actions:
      onRun:
        command: bash
        args: ['{{Task.File.Run}}', '{{Param.KimonoCommand}}', '{{Param.OutputDir}}']
    embeddedFiles:
    - name: Run
      type: TEXT
      data: |
        set -euo pipefail
        refuse() { printf '%s\n' "$*" >&2; exit 2; }
        kimono_command=$1 out=$2
        IFS=$' \t\n' read -r -d '' -a kimono <<< "$kimono_command" || true
        [ "${#kimono[@]}" -gt 0 ] || refuse "KimonoCommand is empty"
        "${kimono[@]}" assemble "$out/frames" --mp4="$out/render.mp4" --sheet="$out/contact_sheet.png" --overwrite
