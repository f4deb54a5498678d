#!/bin/sh
# Installs the Debian 12 packages the Slurm integration test needs (a single-node
# Slurm: controller, node daemon, client commands, and munge for authentication).
# Kept apart from .ci/install-deps because only this test needs them and they
# are ~40 MB that building projmark does not. Idempotent; needs root or sudo.
set -eu
PKGS="slurmctld slurmd slurm-client munge"
if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -z "$missing" ]; then
  echo "slurm-install: all packages present"
  exit 0
fi
echo "slurm-install: installing:$missing"
$SUDO apt-get update -qq
# The packages' maintainer scripts would start the daemons through the init
# system; the test starts its own with its own configuration, so service starts
# are refused during the install (policy-rc.d exit 101), then the policy is
# restored.
policy=/usr/sbin/policy-rc.d
had_policy=0
if [ -e "$policy" ]; then had_policy=1; fi
if [ "$had_policy" -eq 0 ]; then
  printf '#!/bin/sh\nexit 101\n' | $SUDO tee "$policy" >/dev/null
  $SUDO chmod 755 "$policy"
fi
# shellcheck disable=SC2086
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing ||
  { status=$?; [ "$had_policy" -eq 1 ] || $SUDO rm -f "$policy"; exit $status; }
[ "$had_policy" -eq 1 ] || $SUDO rm -f "$policy"
echo "slurm-install: done"
