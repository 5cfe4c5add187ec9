# P2 (µSim) on MyoSuite's MyoArm (the myo-sim package, Apache-2.0, pinned in requirements.txt):
# the human right arm of the MoBL upper-extremity model, 38 joints and 63 muscles, compiled from
# the installed package unchanged. An overlay: on its own it runs the P2 stage at config.yaml's
# sizes; after profiles/tiny.yaml at CI sizes:
#   snakemake --cores 1 --configfile profiles/tiny.yaml profiles/myoarm.yaml \
#     -- results/p2_musim/activity/musim.nc
# What µSim reaches on it, with the command: docs/measurements.md (musim.myoarm).
# The report captions name this profile, also when it is layered over tiny.yaml.
profile: myoarm
musim:
  env:
    model: myoarm
    # the third metacarpal's origin (the base of the palm): MyoArm has no site or body named
    # hand, and with the wrist and fingers locked the palm is where the hand is
    hand: thirdmc_r
    # Locked (removed, welded at their reference angle 0 with every muscle's length range kept):
    # the wrist (deviation_r, flexion_r), the thumb (cmc_flexion, cmc_abduction, mp_flexion_r,
    # ip_flexion_r) and the four fingers (mcp2-5 flexion and abduction, pm2-5, md2-5): 22 of
    # the 38 joints. The cycling paths are a hand path, so the fingers would only add
    # unobserved degrees of freedom to learn. Free: the shoulder girdle (10 joints that
    # MyoArm's equalities drive from the shoulder elevation), elv_angle, shoulder_elv,
    # shoulder1_r2_r, shoulder_rot, elbow_flexion and pro_sup. The 63 muscles all stay
    # controlled (the finger muscles then move nothing).
    locked_joints: [deviation_r, flexion_r, cmc_flexion, cmc_abduction, mp_flexion_r,
                    ip_flexion_r, "mcp*", "pm*", "md*"]
    # The sagittal plane: MyoArm's y is backward, z up; the recorded x maps onto y, y onto z.
    axes: [1, 2]
    # The middle of the hand's reachable workspace in that plane (16384 random poses): 29 cm
    # in front of the shoulder, at its height. MyoArm's home pose (arm hanging) is at the
    # edge of the workspace, where the 40 mm cycling circle would start out of reach.
    centre: auto
  # the committed controllers are arm26 ones: trained here
  use_pretrained: false
