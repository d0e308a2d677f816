#!/bin/sh
# Debian packages the tests use: Xvfb, xdotool and imagemagick (a real window, driven and
# grabbed), poppler-utils (the report read back: pdftotext, pdfinfo, pdftoppm), exiftool
# (EXIF read-back), Hugin's command-line tools (.pto checks), socat (pseudo-terminals), and the xcb libraries
# Qt's xcb platform needs on a bare system, and libwayland-cursor, which the bundle's Wayland
# platform links (`make bundle-check` checks every bundled library finds its own). Installed with apt-get when running as root;
# otherwise the missing ones are named.
PKGS="xvfb xauth xdotool imagemagick poppler-utils libimage-exiftool-perl hugin-tools socat desktop-file-utils appstream shared-mime-info libxcb-cursor0 libxcb-icccm4 libxcb-image0 libxcb-keysyms1 libxcb-randr0 libxcb-render-util0 libxcb-shape0 libxcb-xinerama0 libxkbcommon-x11-0 libegl1 libgl1 libfontconfig1 libdbus-1-3 libwayland-cursor0"
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "installing system packages:$missing" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null && apt-get install -y -qq --no-install-recommends $missing >/dev/null
else
  echo "missing system packages the tests need:$missing" >&2
  echo "install them with:  sudo apt-get install$missing" >&2
  exit 1
fi
