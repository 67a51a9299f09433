#!/bin/sh
# usage: crit2.sh PREDIR POSTDIR -> for each bench target, runs PRE then POST (taskset -c 1), prints "label bench median unit"
for c in ballast-dynamics ballast-riccati ballast-control ballast-multirotor; do
  for f in $(ls $1/crates/$c/benches/*.rs); do
    n=$(basename $f .rs); [ "$n" = side_by_side ] && continue
    for side in pre:$1 post:$2; do
      L=${side%%:*}; D=${side#*:}
      (cd $D && taskset -c 1 cargo bench -q -p $c --bench $n -- --warm-up-time 0.3 --measurement-time 1 --noplot 2>/dev/null) \
      | awk -v L=$L '/time:/ { if (name=="") {name=$1}; gsub(/\[/,""); for(i=1;i<=NF;i++) if($i=="time:") {print L, name, $(i+3), $(i+4)}; name="" ; next} NF==1 {name=$1}'
    done
  done
done
