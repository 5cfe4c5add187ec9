# P2 (µSim) on MyoSuite's MyoElbow (the myo-sim package's myoelbow_2dof6muscles: shoulder
# elevation and elbow flexion, 6 muscles), compiled from the installed package unchanged: the
# smaller MyoSuite arm for laptop scale beside MyoArm (profiles/myoarm.yaml, 63 muscles; what
# µSim reaches on each at config.yaml's sizes: docs/measurements.md, musim.myoarm). MyoArm stays
# in profiles/paper.yaml. An overlay: on its own at config.yaml's sizes, after profiles/tiny.yaml
# at CI sizes:
#   snakemake --cores 1 --configfile profiles/tiny.yaml profiles/myoelbow.yaml \
#     -- results/p2_musim/activity/musim.nc
profile: myoelbow
musim:
  env:
    model: myoelbow
    hand: wrist               # MyoElbow's site at the wrist
    # both joints move the wrist in the sagittal y-z plane (y backward, z up): the recorded x
    # maps onto y, y onto z
    axes: [1, 2]
    # the middle of the wrist's reachable workspace in that plane (16384 random poses); the home
    # pose (arm hanging) is at its edge
    centre: auto
  # the committed controllers are arm26 ones: trained here
  use_pretrained: false
