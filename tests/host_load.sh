# The host-load rule of the real-time tests (sourced), so every test that excuses a result
# on a busy host means the same thing by it:
#   load            the 1-minute load average
#   overloaded L    true when load average L exceeds the number of cores ($cores, set here)
cores=$(nproc)
load() { cut -d' ' -f1 /proc/loadavg; }
overloaded() { awk -v l="$1" -v c="$cores" 'BEGIN { exit !(l > c) }'; }
