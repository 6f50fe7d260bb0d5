# The cost study's choices on val splits and on intel (aces held out), then the held-out runs; each line's output
# in lite-runs.log. CKPT: the network studied (default runs/gridnet-lite); run alone on the machine.
set -e
CKPT=${CKPT:-runs/gridnet-lite}
S="python results/cost/lite_study.py $CKPT"
STREAM="network:;passes=3;keyframe_m=1.0;keyframe_passes=2;keyframe_fuse=4.0"
case "$1" in
val)
  for d in "data/sim-default val" "data/carmen/freiburg-079-cut val"; do
    $S $d "$STREAM" "network:;passes=2;keyframe_m=1.0;keyframe_passes=2;keyframe_fuse=4.0" \
      "network:;passes=2;keyframe_m=1.0;keyframe_passes=1;keyframe_fuse=4.0" \
      "hybrid:;passes=1" "hybrid:;passes=2" "hybrid:;passes=3"
  done ;;
intel)
  $S data/carmen/intel test network:keyframe-search \
    "network:keyframe-search;screen_passes=1" \
    "network:keyframe-search;screen_passes=1;check_passes=1" \
    "network:keyframe-search;screen_passes=1;check_passes=1;screen_keep=2;passes=3" ;;
test)  # held out: the simulator's test worlds and freiburg-079's last 30 %; the shipped network in the same run
  L=runs/gridnet-lite
  for d in "data/sim-default test" "data/carmen/freiburg-079-cut test"; do
    python results/cost/lite_study.py pretrained $d csm-bnb network hybrid
    python results/cost/lite_study.py $L $d "$STREAM" "network:;passes=2;keyframe_m=1.0;keyframe_passes=1;keyframe_fuse=4.0" \
      "network:;passes=2;keyframe_m=1.0;keyframe_passes=2;keyframe_fuse=4.0" "hybrid:;passes=1" "hybrid:;passes=2"
  done ;;
keyframe)  # intel (where settings were chosen) and aces (held out), both networks, the matcher
  for d in intel aces; do
    python results/cost/lite_study.py pretrained data/carmen/$d test csm-bnb-wide network:keyframe-search hybrid:keyframe-wide
    python results/cost/lite_study.py runs/gridnet-lite data/carmen/$d test network:keyframe-search hybrid:keyframe-wide
  done ;;
esac
