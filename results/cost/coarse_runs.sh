# The coarse network (configs/gridnet-coarse.yaml, gridnet-coarse-long.yaml; results/cost/README.md): its choices on
# intel and on the val splits, then the held-out runs (aces; the simulator's test worlds and freiburg-079's last
# 30 %), the matchers in the same run for the times. CKPT: the network studied (default runs/gridnet-coarse-long).
# Run alone on the machine; THREADS=2 fixes the thread count.
set -e
CKPT=${CKPT:-runs/gridnet-coarse-long}
S="python results/cost/lite_study.py $CKPT"
KF="keyframe_m=1.0;keyframe_passes=2;keyframe_fuse=4.0"
case "$1" in
intel)  # keyframe settings chosen here
  $S data/carmen/intel test csm-bnb-wide network:keyframe-search hybrid:keyframe-lean "hybrid:keyframe-lean;passes=2" \
    "hybrid:keyframe-lean;passes=2;arbitrate_window_m=0.25" csm-bnb-wide ;;
aces)  # held out
  $S data/carmen/aces test csm-bnb-wide network:keyframe-search hybrid:keyframe-lean "hybrid:keyframe-lean;passes=2;arbitrate_window_m=0.25" \
    csm-bnb-wide ;;
val)  # 10 Hz settings chosen here
  for d in "data/sim-default val" "data/carmen/freiburg-079-cut val"; do
    $S $d csm-bnb "network:;passes=2;$KF" "network:;passes=3;$KF" "network:;passes=4;$KF" "hybrid:;passes=1" "hybrid:;passes=2" "hybrid:;passes=1;angular_step_factor=1"
  done ;;
test)  # held out: the simulator's test worlds and freiburg-079's last 30 %
  for d in "data/sim-default test" "data/carmen/freiburg-079-cut test"; do
    $S $d csm-bnb "network:;passes=${PASSES:-3};$KF" "hybrid:;passes=${HPASSES:-1}"
  done ;;
esac
