# Skeleton maps: for each skeleton, the BVH node that plays each of the paper's 11 joints (the pose's columns,
# in this order). `data.skeleton=<name>` picks one (conf/data_base.yaml); `data.skeleton=auto` the first map, in
# this file's order, whose 11 names all exist in the corpus's first training BVH. End Sites are nodes named
# `<parent>_End` (gesture_lit/data/bvh.py). A skeleton of your own: add a map here, or give it on the command
# line, e.g. `+data.skeleton_maps.mine="{Spine: ..., ...}" data.skeleton=mine`, or name the nodes directly
# with `data.joints=[...]`. The names are the corpora's published joint names; `auto` checks them on your files.

# The paper's corpus (Takeuchi et al.) and the embedded corpus: the paper's own names.
paper:
  Spine: Spine
  Spine1: Spine1
  Neck: Neck
  Head: Head
  Head_End: Head_End
  LeftArm: LeftArm
  LeftForeArm: LeftForeArm
  LeftHand: LeftHand
  RightArm: RightArm
  RightForeArm: RightForeArm
  RightHand: RightHand

# CMU Graphics Lab mocap as BVH (e.g. ../shared/data/real/cmu_mocap/13_29.bvh): Hips, LowerBack, Spine, Spine1
# (the shoulders' parent), Neck, Neck1, Head. The same names as the paper's, so `auto` reports `paper`.
cmu:
  Spine: Spine
  Spine1: Spine1
  Neck: Neck
  Head: Head
  Head_End: Head_End
  LeftArm: LeftArm
  LeftForeArm: LeftForeArm
  LeftHand: LeftHand
  RightArm: RightArm
  RightForeArm: RightForeArm
  RightHand: RightHand

# ZEGGS and BEAT (Mixamo-like): Hips, Spine, Spine1, Spine2, Spine3 (the shoulders' parent), Neck, Neck1, Head,
# HeadEnd (a joint, not an End Site).
zeggs_beat:
  Spine: Spine
  Spine1: Spine3
  Neck: Neck
  Head: Head
  Head_End: HeadEnd
  LeftArm: LeftArm
  LeftForeArm: LeftForeArm
  LeftHand: LeftHand
  RightArm: RightArm
  RightForeArm: RightForeArm
  RightHand: RightHand

# GENEA 2020 (the Trinity Speech-Gesture dataset): Hips, Spine, Spine1, Spine2, Spine3, Neck, Neck1, Head with
# an End Site.
genea2020:
  Spine: Spine
  Spine1: Spine3
  Neck: Neck
  Head: Head
  Head_End: Head_End
  LeftArm: LeftArm
  LeftForeArm: LeftForeArm
  LeftHand: LeftHand
  RightArm: RightArm
  RightForeArm: RightForeArm
  RightHand: RightHand

# GENEA 2022 / 2023 (Talking With Hands): body_world, b_root, b_spine0..b_spine3, b_neck0, b_head,
# b_head_null; arms b_l_shoulder, b_l_arm, b_l_forearm, b_l_wrist.
genea2022:
  Spine: b_spine0
  Spine1: b_spine3
  Neck: b_neck0
  Head: b_head
  Head_End: b_head_null
  LeftArm: b_l_arm
  LeftForeArm: b_l_forearm
  LeftHand: b_l_wrist
  RightArm: b_r_arm
  RightForeArm: b_r_forearm
  RightHand: b_r_wrist

# Blender rigify (its metarig's deformation bones, exported to BVH): spine (the hips), spine.001 ..
# spine.003 (the chest, the shoulders' parent), spine.004 (neck), spine.006 (head); upper_arm.L, forearm.L,
# hand.L.
rigify:
  Spine: spine.001
  Spine1: spine.003
  Neck: spine.004
  Head: spine.006
  Head_End: spine.006_End
  LeftArm: upper_arm.L
  LeftForeArm: forearm.L
  LeftHand: hand.L
  RightArm: upper_arm.R
  RightForeArm: forearm.R
  RightHand: hand.R

# ReActIdle (../shared/data/real/reactidle/): Blender-style names, pelvis, spine, spine.001, neck, face; the
# arms end at the wrist, forearm.L's End Site (there is no hand joint).
reactidle:
  Spine: spine
  Spine1: spine.001
  Neck: neck
  Head: face
  Head_End: face_End
  LeftArm: upper_arm.L
  LeftForeArm: forearm.L
  LeftHand: forearm.L_End
  RightArm: upper_arm.R
  RightForeArm: forearm.R
  RightHand: forearm.R_End
