#!/usr/bin/env bash
# Reproduces the shipped model (segmentation/riwnet/models/default.pt) and its figures in the
# README: training data, training, the Table-4-like scores per weather subset, an unseen seed,
# real KITTI frames and the foggy-jam pipeline comparison.
#
#   bash segmentation/riwnet/models/reproduce_default.sh WORK_DIR [STEPS]   # all stages
#   RIW_STAGES="eval" bash ... WORK_DIR                                      # only some
#
# Stages (RIW_STAGES, space separated; default all): data train finetune eval kitti jam union
# thresholds (the score-threshold table: seed 4's unseen test split, the test split, kitti-mini).
# train: 6000 steps from scratch on seed 1's 7 scenes (stage1.pt); finetune: every weight from
# stage1.pt, a new 5000-step schedule on those and seed 3's 21 scenes (default.pt). Each
# resumes its checkpoint when it exists (Ctrl-C and rerun). Needs ./build.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../../.." && pwd)
WORK=${1:?usage: reproduce_default.sh WORK_DIR [STEPS]}
STEPS=${2:-$(sed -n 's/^ *steps: *\([0-9]*\).*/\1/p' "$ROOT/segmentation/riwnet/models/riwnet_default.yaml")}
STAGES=${RIW_STAGES:-data train finetune eval kitti jam union thresholds}
CLI="$ROOT/build/apps/riwslam"
CONFIG="$ROOT/segmentation/riwnet/models/riwnet_default.yaml"
KITTI=${RIW_KITTI_MINI:-$ROOT/../shared/data/kitti-mini/sequences}
MODEL=${RIW_MODEL:-$WORK/default.pt}
export OMP_WAIT_POLICY=passive   # LibTorch's idle threads would spin against the data loader
mkdir -p "$WORK"
has() { [[ " $STAGES " == *" $1 "* ]]; }

if has data; then
  # Training set: 7 scenes x 133 frames x 6 weathers (seed 1); unseen seed 2 for generalisation.
  [[ -f "$WORK/seg_data_s1/dataset.json" ]] || "$CLI" synth-dataset --out "$WORK/seg_data_s1" --seed 1
  [[ -f "$WORK/seg_data_s2/dataset.json" ]] || "$CLI" synth-dataset --out "$WORK/seg_data_s2" --seed 2 --scenes 3 --frames 60
  # Fine-tuning set: 21 more scenes x 45 frames (seed 3), for variety rather than length.
  [[ -f "$WORK/seg_data_s3/dataset.json" ]] || "$CLI" synth-dataset --out "$WORK/seg_data_s3" --seed 3 --scenes 21 --frames 45
fi

if has train && [[ ! -f "$WORK/stage1.pt" ]]; then
  resume=()
  [[ -f "$WORK/stage1.ckpt" ]] && resume=(--resume "$WORK/stage1.ckpt")
  "$CLI" train --data "$WORK/seg_data_s1" --config "$CONFIG" --out "$WORK/stage1.pt" \
    --checkpoint "$WORK/stage1.ckpt" --seed 1 --steps "$STEPS" "${resume[@]}"
fi

if has finetune; then
  # --init starts a run; --resume continues it (they do not combine).
  start=(--init "$WORK/stage1.pt")
  [[ -f "$WORK/default.ckpt" ]] && start=(--resume "$WORK/default.ckpt")
  "$CLI" train --data "$WORK/seg_data_s1" --data "$WORK/seg_data_s3" --config "$CONFIG" --out "$WORK/default.pt" \
    --checkpoint "$WORK/default.ckpt" --seed 3 --steps "${FINETUNE_STEPS:-5000}" "${start[@]}"
fi

if has eval; then
  "$CLI" segment-eval --model "$MODEL" --data "$WORK/seg_data_s1" --split test | tee "$WORK/eval_test.txt"
  "$CLI" segment-eval --model "$MODEL" --data "$WORK/seg_data_s1" --split test --json > "$WORK/eval_test.json"
  "$CLI" segment-eval --model "$MODEL" --data "$WORK/seg_data_s2" --split all | tee "$WORK/eval_unseen.txt"
  "$CLI" segment-eval --model "$MODEL" --data "$WORK/seg_data_s2" --split all --json > "$WORK/eval_unseen.json"
fi

if has kitti; then
  # The segmenter as the pipeline runs it (masks cut to the scan's clusters, lidar_refine=1), with
  # overlays of the labelled points, the network's masks alone (lidar_refine=0), and the cut
  # masks with the static check (static_check=1).
  for seq in 01 05 07 08; do
    "$CLI" segment-eval --model "$MODEL" --kitti "$KITTI/$seq" --overlay "$WORK/overlay_kitti_$seq" | tee "$WORK/eval_kitti_$seq.txt"
    "$CLI" segment-eval --model "$MODEL" --kitti "$KITTI/$seq" --json > "$WORK/eval_kitti_$seq.json"
    "$CLI" segment-eval --segmenter riwnet --segmenter-option "model=$MODEL" --segmenter-option lidar_refine=0 \
      --kitti "$KITTI/$seq" --json > "$WORK/eval_kitti_network_$seq.json"
    "$CLI" segment-eval --segmenter riwnet --segmenter-option "model=$MODEL" --segmenter-option static_check=1 \
      --kitti "$KITTI/$seq" --json > "$WORK/eval_kitti_static_check_$seq.json"
    "$CLI" segment --model "$MODEL" --sequence "$KITTI/$seq" --out "$WORK/segment_kitti_$seq"
  done
fi

if has jam; then
  # The demo's sequence; masks taken a fixed lag late so the comparison repeats run to run.
  [[ -d "$WORK/jam/sequences/00" ]] || "$CLI" synth --out "$WORK/jam" --sequence 00 --frames 300 --seed 7 --scenario jam --weather fog
  printf 'deterministic_masks: true\n' > "$WORK/deterministic.yaml"
  "$CLI" compare --sequence "$WORK/jam/sequences/00" --segmenters none,riwnet,oracle --image-variant image_2_fog \
    --lengths 10,20,50 --config "$WORK/deterministic.yaml" --segmenter-option "riwnet:model=$MODEL" \
    --no-progress --out "$WORK/jam_compare"
  cat "$WORK/jam_compare/compare.txt"
fi

if has union; then
  # The model with the LiDAR motion segmenter (issue 13): real frames (also with riwnet's static
  # check, the configuration that meets the kitti-mini goals) and the jam.
  for seq in 01 05 07 08; do
    "$CLI" segment-eval --segmenter union --segmenter-option members=riwnet,lidar-motion \
      --segmenter-option "riwnet.model=$MODEL" --kitti "$KITTI/$seq" --json > "$WORK/eval_kitti_union_$seq.json"
    "$CLI" segment-eval --segmenter union --segmenter-option members=riwnet,lidar-motion \
      --segmenter-option "riwnet.model=$MODEL" --segmenter-option riwnet.static_check=1 \
      --kitti "$KITTI/$seq" --json > "$WORK/eval_kitti_union_static_check_$seq.json"
  done
  "$CLI" compare --sequence "$KITTI/01" --segmenters none,riwnet,lidar-motion,union,oracle \
    --segmenter-option "riwnet:model=$MODEL" --segmenter-option union:members=riwnet,lidar-motion \
    --segmenter-option "union:riwnet.model=$MODEL" --no-progress --out "$WORK/cmp01_all"
  printf 'deterministic_masks: true\n' > "$WORK/deterministic.yaml"
  "$CLI" compare --sequence "$WORK/jam/sequences/00" --segmenters lidar-motion,union --image-variant image_2_fog \
    --lengths 10,20,50 --config "$WORK/deterministic.yaml" --segmenter-option union:members=riwnet,lidar-motion \
    --segmenter-option "union:riwnet.model=$MODEL" --no-progress --out "$WORK/jam_cmp_union"
  cat "$WORK/cmp01_all/compare.txt" "$WORK/jam_cmp_union/compare.txt"
fi

if has thresholds; then
  # 60 short scenes no training saw (also the 88-scene experiment's extra data, README).
  [[ -f "$WORK/seg_data_s4/dataset.json" ]] ||
    "$CLI" synth-dataset --out "$WORK/seg_data_s4" --seed 4 --scenes 60 --frames 16 --test-fraction 0.1
  # All 60 unseen scenes: the README's most reliable unseen-seed figure (73.64 %); 30 of seed 5 (77.53 %).
  "$CLI" segment-eval --model "$MODEL" --data "$WORK/seg_data_s4" --split all --json > "$WORK/eval_unseen_seed4.json"
  [[ -f "$WORK/seg_data_s5/dataset.json" ]] ||
    "$CLI" synth-dataset --out "$WORK/seg_data_s5" --seed 5 --scenes 30 --frames 16 --test-fraction 0.1
  "$CLI" segment-eval --model "$MODEL" --data "$WORK/seg_data_s5" --split all --json > "$WORK/eval_unseen_seed5.json"
  for t in 0.3 0.4 0.5; do
    # The network's masks alone (lidar_refine=0), as the README's table.
    opts=(--segmenter riwnet --segmenter-option "model=$MODEL" --segmenter-option "score_threshold=$t"
      --segmenter-option lidar_refine=0)
    "$CLI" segment-eval "${opts[@]}" --data "$WORK/seg_data_s4" --split test --json > "$WORK/threshold_${t}_seed4.json"
    "$CLI" segment-eval "${opts[@]}" --data "$WORK/seg_data_s1" --subset clear --split test --json > "$WORK/threshold_${t}_test.json"
    for seq in 01 05 07 08; do
      "$CLI" segment-eval "${opts[@]}" --kitti "$KITTI/$seq" --json > "$WORK/threshold_${t}_kitti_$seq.json"
    done
  done
fi
