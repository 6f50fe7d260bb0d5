# The encode-once network (configs/gridwarp.yaml, results/cost/README.md): its choices on val splits and on intel
# (aces held out), then the held-out runs, the matchers in the same run for the times. CKPT: the network studied
# (default runs/gridwarp). Run alone on the machine; THREADS=2 fixes the thread count.
set -e
CKPT=${CKPT:-runs/gridwarp}
S="python results/cost/lite_study.py $CKPT"
KF="keyframe_m=1.0;keyframe_passes=2;keyframe_fuse=4.0"
case "$1" in
val)
  for d in "data/sim-default val" "data/carmen/freiburg-079-cut val"; do
    $S $d "network:;passes=3;$KF" "network:;passes=4;$KF" "network:;passes=5;$KF" "network:;passes=5;keyframe_m=1.0;keyframe_passes=3;keyframe_fuse=4.0" \
      "hybrid:;passes=1" "hybrid:;passes=2" "hybrid:;passes=3"
  done ;;
intel)
  $S data/carmen/intel test network:keyframe-search "network:keyframe-search;screen_keep=5;passes=5" \
    hybrid:keyframe-wide hybrid:keyframe-lean ;;
test)  # held out: the simulator's test worlds and freiburg-079's last 30 %
  for d in "data/sim-default test" "data/carmen/freiburg-079-cut test"; do
    $S $d csm-bnb "network:;passes=${PASSES:-4};$KF" "hybrid:;passes=${HPASSES:-1}"
  done ;;
keyframe)  # intel (where settings were chosen) and aces (held out), the wide matcher in the same run
  for d in intel aces; do
    $S data/carmen/$d test csm-bnb-wide network:keyframe-search hybrid:keyframe-wide hybrid:keyframe-lean
  done ;;
esac
