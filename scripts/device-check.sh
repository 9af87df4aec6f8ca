#!/usr/bin/env bash
# The hardware-GPU check, run in one go on a lent device machine (see docs/consistency.md,
# "On a hardware GPU"). Expects, carried from the development machine:
#   .gl/      Vulkan/EGL loader .debs (the device tool's README recipe)
#   .device/  a stripped release build: .device/railsweep
# Writes its report under $OUT (or ./device-out when $OUT is unset).
set -uo pipefail
out=${OUT:-device-out}
mkdir -p "$out"
for f in .gl/*.deb; do dpkg -x "$f" /; done
ldconfig
if [ -f /usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json ]; then
    export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
fi
bin=.device/railsweep
{
    nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>&1 | head -3
    echo "== consistency, exact shader, 10,000 random variants"
    timeout 180 "$bin" check --random 10000
    echo "== consistency, fast shader, 10,000 random variants"
    timeout 120 "$bin" check --random 10000 --fast
    echo "== consistency, sweeps/consistency.toml"
    timeout 60 "$bin" check sweeps/consistency.toml
    echo "== subnormals: a run decaying to 3e-41 m (below f32's normal range), GPU against CPU"
    # Does the device flush subnormal f32 to zero? Then its amplitude column reads 0 where
    # the CPU's reads 2.8e-41; growth_rate and frequency are empty on both either way.
    sed -n '/^const SUBNORMAL_SWEEP/,/^"#;/p' tests/it/metrics.rs | sed '1s/.*r#"//; $d' > "$out/subnormal.toml"
    timeout 60 "$bin" run "$out/subnormal.toml" --backend gpu --out /tmp/sub-gpu > /dev/null
    timeout 60 "$bin" run "$out/subnormal.toml" --backend cpu --out /tmp/sub-cpu > /dev/null
    cut -d, -f1,2,5-8 /tmp/sub-gpu/variants.csv /tmp/sub-cpu/variants.csv
    cmp /tmp/sub-gpu/variants.csv /tmp/sub-cpu/variants.csv && echo "variants.csv identical"
    echo "== bench"
    timeout 150 "$bin" bench
    echo "== bench, every term on a curve, GPU"
    timeout 60 "$bin" bench --workload curving-bogie --backend gpu
} 2>&1 | grep -v XDG_RUNTIME_DIR | tee "$out/device-report.txt"
