# Sourced by the bench scripts: with SPLIT_CORES=1 on a machine of two cores or more, on_server and
# on_load (taskset prefixes) put the server on the first half of the cores and the load tester on the
# other half, so that neither takes the other's; otherwise both are empty (every core shared).
ncpu=$(nproc)
on_server=()
on_load=()
if [ "${SPLIT_CORES:-0}" = 1 ] && [ "$ncpu" -ge 2 ]; then
  half=$((ncpu / 2))
  on_server=(taskset -c "0-$((half - 1))")
  on_load=(taskset -c "$half-$((ncpu - 1))")
fi
