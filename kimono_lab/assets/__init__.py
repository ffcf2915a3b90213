"""The sample kimono's asset build (kimono_lab.build_assets): body, garment, poses, cloth, checks."""
