# deps.sh: the Debian packages the project needs, and their installation (sourced by
# tools/run-tests and tools/demo). Installs only what is missing; needs root to install.
WIM_DEBIAN_PACKAGES=(
	meson ninja-build pkg-config gcc clang libclang-rt-14-dev clang-format
	libcmocka-dev liblapacke-dev liblapack-dev libblas-dev libfftw3-dev zlib1g-dev libdeflate-dev libzstd-dev
	libjansson-dev libyaml-dev libsqlite3-dev sqlite3 libmosquitto-dev mosquitto
	mosquitto-clients cyclonedds-dev cyclonedds-tools libsystemd-dev systemd python3
)

wim_install_deps() {
	local missing=()
	for p in "${WIM_DEBIAN_PACKAGES[@]}"; do
		if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
			missing+=("$p")
		fi
	done
	[ ${#missing[@]} -eq 0 ] && return 0
	echo "installing: ${missing[*]}"
	if [ "$(id -u)" != 0 ]; then
		echo "error: missing Debian packages and not root; run: apt-get install -y ${missing[*]}" >&2
		exit 1
	fi
	export DEBIAN_FRONTEND=noninteractive
	apt-get update -q
	apt-get install -y -q "${missing[@]}"
}
