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
# See docs/farm.md.
specificationVersion: 'jobtemplate-2023-09'
name: 'Kimono render'
parameterDefinitions:
- name: SceneFile
  type: PATH
  objectType: FILE
  dataFlow: IN
  description: The driven scene (.blend) with the garment, its armature and body.
- name: MotionKind
  type: STRING
  allowedValues: [none, bvh, fbx, kinect]
  default: none
  description: The motion the armature follows (none keeps the scene's own animation).
- name: MotionFile
  type: STRING
  default: ''
  description: The clip or Kinect table (a path the workers see), with MotionKind.
- name: BvhScale
  type: FLOAT
  default: 0.056
  description: Scale of a BVH clip (CMU clips are in inches; 0.056 gives about metres).
- name: BoneMap
  type: STRING
  default: ''
  description: A bone map file (JSON) instead of the presets' detection; empty for none.
- name: FrameStart
  type: INT
  default: 1
- name: FrameEnd
  type: INT
  default: 48
- name: ChunkSize
  type: INT
  default: 8
  minValue: 1
  description: Frames one render task renders.
- name: Engine
  type: STRING
  allowedValues: [CYCLES, EEVEE, WORKBENCH]
  default: CYCLES
- name: Resolution
  type: STRING
  default: 1280x720
- name: Samples
  type: INT
  default: 16
  minValue: 1
- name: OutputDir
  type: PATH
  objectType: DIRECTORY
  dataFlow: OUT
  description: Where prepared.blend, frames/, render.mp4 and contact_sheet.png go.
- name: KimonoCommand
  type: STRING
  default: blender -c kimono
  description: How a worker runs the add-on's command line (where the extension is installed).
- name: BlenderCommand
  type: STRING
  default: blender
  description: How a worker runs Blender; the prepared file needs no add-on.
steps:
- name: Prepare
  script:
    actions:
      onRun:
        command: bash
        args: ['{{Task.File.Run}}']
    embeddedFiles:
    - name: Run
      type: TEXT
      data: |
        set -euo pipefail
        mkdir -p '{{Param.OutputDir}}'
        motion=()
        case '{{Param.MotionKind}}' in
          bvh) motion=(--bvh '{{Param.MotionFile}}' --bvh-scale '{{Param.BvhScale}}') ;;
          fbx) motion=(--fbx '{{Param.MotionFile}}') ;;
          kinect) motion=(--kinect '{{Param.MotionFile}}') ;;
        esac
        if [ -n '{{Param.BoneMap}}' ]; then motion+=(--bone-map '{{Param.BoneMap}}'); fi
        {{Param.KimonoCommand}} farm-prepare '{{Param.SceneFile}}' "${motion[@]}" \
          --frames '{{Param.FrameStart}}:{{Param.FrameEnd}}' --engine '{{Param.Engine}}' \
          --resolution '{{Param.Resolution}}' --samples '{{Param.Samples}}' \
          --out '{{Param.OutputDir}}/prepared.blend' --overwrite
        {{Param.KimonoCommand}} check-farm '{{Param.OutputDir}}/prepared.blend'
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
        args: ['{{Task.File.Run}}']
    embeddedFiles:
    - name: Run
      type: TEXT
      data: |
        set -euo pipefail
        start={{Task.Param.ChunkStart}}
        end=$(( start + {{Param.ChunkSize}} - 1 ))
        if [ "$end" -gt {{Param.FrameEnd}} ]; then end={{Param.FrameEnd}}; fi
        mkdir -p '{{Param.OutputDir}}/frames'
        {{Param.BlenderCommand}} -b '{{Param.OutputDir}}/prepared.blend' \
          -o '{{Param.OutputDir}}/frames/frame_####' -F PNG -x 1 -s "$start" -e "$end" -a
- name: Assemble
  dependencies:
  - dependsOn: Render
  script:
    actions:
      onRun:
        command: bash
        args: ['{{Task.File.Run}}']
    embeddedFiles:
    - name: Run
      type: TEXT
      data: |
        set -euo pipefail
        {{Param.KimonoCommand}} assemble '{{Param.OutputDir}}/frames' \
          --mp4 '{{Param.OutputDir}}/render.mp4' --sheet '{{Param.OutputDir}}/contact_sheet.png' --overwrite
