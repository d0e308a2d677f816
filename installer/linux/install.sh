#!/bin/sh
# Install SIMS for this user from the unpacked archive (make bundle), or remove it:
#
#     ./install.sh             # into ~/.local (the program, the `sims` command, the menu entry)
#     ./install.sh --remove    # take all of it out again (walks, sessions and settings stay)
#
# PREFIX=/some/where ./install.sh installs there instead of ~/.local. Nothing outside PREFIX
# is written, and nothing needs root.
set -eu

HERE=$(cd "$(dirname "$0")" && pwd)
PREFIX=${PREFIX:-$HOME/.local}
DATA=${XDG_DATA_HOME:-$PREFIX/share}
APP=$PREFIX/lib/sims
BIN=$PREFIX/bin

refresh() {
    # the menu and the file manager pick up the entry and the file types (where installed)
    if command -v update-mime-database >/dev/null 2>&1; then
        update-mime-database "$DATA/mime" >/dev/null 2>&1 || true
    fi
    if command -v update-desktop-database >/dev/null 2>&1; then
        update-desktop-database "$DATA/applications" >/dev/null 2>&1 || true
    fi
    if command -v gtk-update-icon-cache >/dev/null 2>&1; then
        gtk-update-icon-cache -q -t "$DATA/icons/hicolor" >/dev/null 2>&1 || true
    fi
}

ours() {
    # a folder this installer made: the bundle's program and its sims_core beside it
    [ -x "$APP/sims" ] && [ -d "$APP/_internal/sims_core" ]
}

remove() {
    if [ -e "$APP" ] && ! ours; then
        echo "install.sh: $APP is not a SIMS this installer made; leaving it alone" >&2
        exit 1
    fi
    rm -rf "$APP"
    if [ -L "$BIN/sims" ]; then rm -f "$BIN/sims"; fi
    rm -f "$DATA/applications/org.sims.Sims.desktop" \
          "$DATA/icons/hicolor/scalable/apps/org.sims.Sims.svg" \
          "$DATA/mime/packages/org.sims.Sims.xml" \
          "$DATA/metainfo/org.sims.Sims.metainfo.xml"
}

case "${1:-}" in
    --remove|--uninstall)
        remove
        refresh
        echo "SIMS removed from $PREFIX (walks, sessions and ~/.config/SIMS are kept)"
        exit 0 ;;
    "") ;;
    *)
        echo "usage: $0 [--remove]" >&2
        exit 2 ;;
esac

if [ ! -x "$HERE/sims/sims" ]; then
    echo "install.sh: $HERE/sims/sims is missing: run this from the unpacked archive" >&2
    exit 1
fi
if [ -e "$BIN/sims" ] && [ ! -L "$BIN/sims" ]; then
    echo "install.sh: $BIN/sims exists and is not this installer's link; move it away first" >&2
    exit 1
fi

remove                                   # an earlier version goes first
mkdir -p "$APP" "$BIN"
cp -a "$HERE/sims/." "$APP/"
ln -s "$APP/sims" "$BIN/sims"
# the menu's PATH may lack ~/.local/bin: the entry names the program by its full path
mkdir -p "$DATA/applications"
sed -e "s|^Exec=sims |Exec=\"$APP/sims\" |" -e "s|^TryExec=sims\$|TryExec=$APP/sims|" \
    "$HERE/share/org.sims.Sims.desktop" > "$DATA/applications/org.sims.Sims.desktop"
chmod 644 "$DATA/applications/org.sims.Sims.desktop"
install -Dm644 "$HERE/share/org.sims.Sims.svg" "$DATA/icons/hicolor/scalable/apps/org.sims.Sims.svg"
install -Dm644 "$HERE/share/org.sims.Sims.mime.xml" "$DATA/mime/packages/org.sims.Sims.xml"
install -Dm644 "$HERE/share/org.sims.Sims.metainfo.xml" "$DATA/metainfo/org.sims.Sims.metainfo.xml"
refresh

echo "SIMS installed in $APP; the command is $BIN/sims and the menu has an entry."
case ":$PATH:" in
    *":$BIN:"*) ;;
    *) echo "note: $BIN is not on your PATH; add it (e.g. in ~/.profile) to type 'sims'" ;;
esac
