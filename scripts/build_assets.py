"""Build the sample kimono assets (body, armature, kimono, 18 target shapes, validation
shapes, manifest, base.blend) deterministically with headless Blender (bpy wheel).

    python scripts/build_assets.py                    # everything, final quality
    python scripts/build_assets.py --quality draft    # fast iteration (fewer substeps)
    python scripts/build_assets.py --only-base        # body + kimono + rest settle only
    python scripts/build_assets.py --only ShoulderLeft_39 --only V3_A45
    python scripts/build_assets.py --render-only      # contact sheets of what is built
    python scripts/build_assets.py --refresh-base     # base.blend's collar edge and bone weights only
    python scripts/build_assets.py --from-anny-wheel anny-0.6.2-py3-none-any.whl

The work is ``kimono_lab.build_assets``; ``--help`` lists the options.
"""
from kimono_lab import build_assets

if __name__ == "__main__":
    build_assets.main()
