#!/bin/bash
# The stage choices of docs/stereo.md on the scenes compare.sh wrote (OUT/<path>-<seed>/scene):
# flow method and order, ground points, Eq. 7 form. Prints path, variant and stereo-eval's numbers.
#   docs/stereo/variants.sh OUT [SEEDS...]
set -euo pipefail
E=${EGOTRACK:-build/bin/egotrack}
OUT=$1; shift
SEEDS=${*:-1}
for P in forward turning lateral; do
  for S in $SEEDS; do
    for V in "default" "stereo.compensated_flow=false" "stereo.flow=dis-fast" "stereo.flow=dis-ultrafast" \
             "stereo.flow=farneback" "stereo.vo_ground_seed=false" "stereo.vo_ground_only=true" \
             "stereo.vo_discrete=false" "stereo.min_texture=0" "stereo.residual_normalize=false"; do
      args=(); [ "$V" = default ] || args=(--set "$V")
      $E stereo-eval "$OUT/$P-$S/scene" --json "${args[@]}" | python3 -c "
import json,sys; j=json.load(sys.stdin); o=j['odometry']; e=j['evidence']
print('$P $S %-32s flowEPE %.2f/%.2f  dV med %.2f%% within4 %.0f%%  egoflow %.2f%%  ev obj %.3f bg %.4f  lit bg %.1f%%  ms flow %.1f total %.1f' % ('$V',
  j['flow']['epe_mean'], j['flow']['epe_median'], 100*o['translation_error']['median'], 100*o['within_4pct'],
  100*o['ego_flow_error']['median'], e['mean_objects'], e['mean_background'], 100*e['lit_background'], j['ms']['flow'], j['ms']['total']))"
    done
  done
done
