#!/bin/bash
# boards/common/usb-gadget/emask-gadget against a fake configfs tree in a
# temporary directory (EMASK_CONFIGFS, EMASK_UDC_DIR): what `up` creates, in
# which order (every f_hid attribute, report_desc above all, before the link
# into the configuration; the UDC last), idempotency, `down` removing
# everything innermost first, and the plain error messages.
#
#   emask_gadget_test.sh SCRIPT DESCRIPTOR_TOOL
set -u

SCRIPT=$1
TOOL=$2
failures=0
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT

fail() {
    printf 'FAIL: %s\n' "$*" >&2
    failures=$((failures + 1))
}
expect_eq() { # WHAT ACTUAL EXPECTED
    [ "$2" = "$3" ] || fail "$1: got '$2', expected '$3'"
}
expect_contains() { # WHAT TEXT NEEDLE
    case $2 in
    *"$3"*) ;;
    *) fail "$1: '$2' does not contain '$3'" ;;
    esac
}
# line_of MODE TEXT FILE: the first line number that is TEXT (MODE -x) or
# contains it (MODE -e), or 0.
line_of() {
    local n
    if [ "$1" = -x ]; then
        n=$(grep -n -x -F -m1 -- "$2" "$3" | cut -d: -f1)
    else
        n=$(grep -n -F -m1 -- "$2" "$3" | cut -d: -f1)
    fi
    printf '%s' "${n:-0}"
}
# expect_before [-e] FIRST SECOND FILE: whole trace lines, or with -e
# substrings (strace output).
expect_before() {
    local mode=-x a b
    if [ "$1" = -e ]; then
        mode=-e
        shift
    fi
    a=$(line_of "$mode" "$1" "$3")
    b=$(line_of "$mode" "$2" "$3")
    if [ "$a" = 0 ] || [ "$b" = 0 ] || [ "$a" -ge "$b" ]; then
        fail "'$1' (line $a) must come before '$2' (line $b) in $(basename "$3")"
    fi
}
attr() { cat "$G/$1" 2>/dev/null; }

fresh_tree() {
    rm -rf "$T/cfg" "$T/udc" "$T/trace"
    mkdir -p "$T/cfg/usb_gadget" "$T/udc/dummy_udc.0"
}
is_empty_dir() { [ -d "$1" ] && [ -z "$(ls -A "$1")" ]; }

export EMASK_CONFIGFS=$T/cfg EMASK_UDC_DIR=$T/udc EMASK_HID_DESCRIPTOR_TOOL=$TOOL EMASK_GADGET_TRACE=$T/trace
export EMASK_SHARE_DIR=$T/no-share
G=$T/cfg/usb_gadget/emask
gadget() { "$SCRIPT" "$@" >"$T/out" 2>&1; }
out() { cat "$T/out"; }

# --- up: every attribute, the link and the binding --------------------------
fresh_tree
gadget up --udc dummy_udc.0 --speed high --serial TEST123
expect_eq "up exit status" "$?" 0
expect_contains "up message" "$(out)" "up on dummy_udc.0: 1024-byte reports, serial TEST123"
expect_eq idVendor "$(attr idVendor)" 0x1209
expect_eq idProduct "$(attr idProduct)" 0xe4a5
expect_eq bcdUSB "$(attr bcdUSB)" 0x0200
expect_eq max_speed "$(attr max_speed)" high-speed
expect_eq manufacturer "$(attr strings/0x409/manufacturer)" emask
expect_eq product "$(attr strings/0x409/product)" "emask capture appliance"
expect_eq serialnumber "$(attr strings/0x409/serialnumber)" TEST123
expect_eq configuration "$(attr configs/c.1/strings/0x409/configuration)" "emask HID"
expect_eq MaxPower "$(attr configs/c.1/MaxPower)" 500
expect_eq protocol "$(attr functions/hid.usb0/protocol)" 0
expect_eq subclass "$(attr functions/hid.usb0/subclass)" 0
expect_eq report_length "$(attr functions/hid.usb0/report_length)" 1024
"$TOOL" --size 1024 --out "$T/expected.bin"
cmp -s "$G/functions/hid.usb0/report_desc" "$T/expected.bin" || fail "report_desc differs from emask-hid-descriptor --size 1024"
expect_eq "report_desc size" "$(wc -c <"$G/functions/hid.usb0/report_desc")" 60
[ -L "$G/configs/c.1/hid.usb0" ] || fail "configs/c.1/hid.usb0 is not a symlink"
expect_eq "link target" "$(readlink -f "$G/configs/c.1/hid.usb0")" "$(readlink -f "$G/functions/hid.usb0")"
expect_eq UDC "$(attr UDC)" dummy_udc.0

# Order: attributes before the link (they are EBUSY after it), the UDC last.
link="link configs/c.1/hid.usb0 -> functions/hid.usb0"
expect_before "write functions/hid.usb0/protocol = 0" "$link" "$T/trace"
expect_before "write functions/hid.usb0/subclass = 0" "$link" "$T/trace"
expect_before "write functions/hid.usb0/report_length = 1024" "$link" "$T/trace"
expect_before "write functions/hid.usb0/report_desc < 60 bytes" "$link" "$T/trace"
expect_before "mkdir functions/hid.usb0" "write functions/hid.usb0/protocol = 0" "$T/trace"
expect_before "mkdir configs/c.1" "$link" "$T/trace"
expect_before "$link" "write UDC = dummy_udc.0" "$T/trace"
expect_eq "last step of up" "$(tail -n1 "$T/trace")" "write UDC = dummy_udc.0"
expect_eq "first step of up" "$(head -n1 "$T/trace")" "mkdir ."

# The same order seen from the kernel's side, when strace can run here.
if command -v strace >/dev/null 2>&1 && strace -f -o /dev/null true 2>/dev/null; then
    fresh_tree
    # The descriptor from an installed file: the tool may be a sanitizer
    # build, and LeakSanitizer refuses to run under ptrace.
    mkdir -p "$T/strace-share"
    "$TOOL" --size 1024 --out "$T/strace-share/hid-report-descriptor-1024.bin"
    EMASK_HID_DESCRIPTOR_TOOL="" EMASK_SHARE_DIR=$T/strace-share \
        strace -f -qq -e trace=openat,symlink,symlinkat -o "$T/strace" \
        "$SCRIPT" up --udc dummy_udc.0 --serial S1 >"$T/out" 2>&1 || fail "up under strace failed: $(out)"
    grep -v ENOENT "$T/strace" >"$T/strace.ok"
    expect_before -e "hid.usb0/report_length\", O_WRONLY" "configs/c.1/hid.usb0\")" "$T/strace.ok"
    expect_before -e "hid.usb0/report_desc\", O_WRONLY" "configs/c.1/hid.usb0\")" "$T/strace.ok"
    expect_before -e "configs/c.1/hid.usb0\")" "emask/UDC\", O_WRONLY" "$T/strace.ok"
else
    printf 'note: strace unavailable, order checked through EMASK_GADGET_TRACE only\n'
fi

# --- idempotent up, status ---------------------------------------------------
fresh_tree
gadget up --udc dummy_udc.0 --serial TEST123
lines=$(wc -l <"$T/trace")
gadget up --udc dummy_udc.0 --serial TEST123
expect_eq "second up exit status" "$?" 0
expect_contains "second up message" "$(out)" "already up on dummy_udc.0"
expect_eq "second up changes nothing" "$(wc -l <"$T/trace")" "$lines"
gadget status
expect_eq "status exit status (up)" "$?" 0
expect_contains "status" "$(out)" "report_length 1024"
expect_contains "status" "$(out)" "udc           dummy_udc.0"
expect_contains "status" "$(out)" "serial        TEST123"

# Other settings rebuild it: full speed, 64-byte reports.
gadget up --udc dummy_udc.0 --speed full --serial TEST123
expect_eq "up --speed full exit status" "$?" 0
expect_contains "rebuild message" "$(out)" "rebuilding emask"
expect_eq "report_length (full)" "$(attr functions/hid.usb0/report_length)" 64
expect_eq "max_speed (full)" "$(attr max_speed)" full-speed
"$TOOL" --size 64 --out "$T/expected64.bin"
cmp -s "$G/functions/hid.usb0/report_desc" "$T/expected64.bin" || fail "report_desc differs from --size 64"

# --- down: everything, innermost first ---------------------------------------
: >"$T/trace"
gadget down
expect_eq "down exit status" "$?" 0
is_empty_dir "$T/cfg/usb_gadget" || fail "down left $(ls -A "$T/cfg/usb_gadget")"
expect_eq "first step of down" "$(head -n1 "$T/trace")" "write UDC = "
expect_before "write UDC = " "unlink configs/c.1/hid.usb0" "$T/trace"
expect_before "unlink configs/c.1/hid.usb0" "rmdir configs/c.1/strings/0x409" "$T/trace"
expect_before "rmdir configs/c.1/strings/0x409" "rmdir configs/c.1" "$T/trace"
expect_before "rmdir configs/c.1" "rmdir functions/hid.usb0" "$T/trace"
expect_before "rmdir functions/hid.usb0" "rmdir strings/0x409" "$T/trace"
expect_eq "last step of down" "$(tail -n1 "$T/trace")" "rmdir ."
gadget down
expect_eq "second down exit status" "$?" 0
expect_contains "second down" "$(out)" "down already"
gadget status
expect_eq "status exit status (down)" "$?" 3

# --- UDC choice --------------------------------------------------------------
fresh_tree
gadget up --serial AUTO
expect_eq "auto UDC exit status" "$?" 0
expect_eq "auto UDC" "$(attr UDC)" dummy_udc.0
gadget down

fresh_tree
mkdir "$T/udc/dummy_udc.1"
gadget up --serial X
expect_eq "two UDCs exit status" "$?" 1
expect_contains "two UDCs" "$(out)" "several UDCs"
expect_contains "two UDCs" "$(out)" "--udc NAME"
is_empty_dir "$T/cfg/usb_gadget" || fail "a refused up left files behind"
gadget up --udc dummy_udc.1 --serial X
expect_eq "chosen UDC" "$(attr UDC)" dummy_udc.1
gadget down

fresh_tree
rmdir "$T/udc/dummy_udc.0"
gadget up --serial X
expect_eq "no UDC exit status" "$?" 1
expect_contains "no UDC" "$(out)" "no USB device controller in $T/udc"
fresh_tree
gadget up --udc dummy_udc.7 --serial X
expect_eq "unknown UDC exit status" "$?" 1
expect_contains "unknown UDC" "$(out)" "no UDC dummy_udc.7 in $T/udc (present: dummy_udc.0)"

# --- configfs missing, libcomposite missing -----------------------------------
EMASK_CONFIGFS=$T/nowhere "$SCRIPT" up --serial X >"$T/out" 2>&1
expect_eq "no configfs exit status" "$?" 1
expect_contains "no configfs" "$(out)" "configfs not mounted at $T/nowhere: modprobe libcomposite"
mkdir -p "$T/bare"
EMASK_CONFIGFS=$T/bare "$SCRIPT" status >"$T/out" 2>&1
expect_eq "no libcomposite exit status" "$?" 1
expect_contains "no libcomposite" "$(out)" "modprobe libcomposite"

# --- bad options ---------------------------------------------------------------
fresh_tree
gadget up --speed fast
expect_eq "bad speed exit status" "$?" 1
expect_contains "bad speed" "$(out)" "--speed fast: expected full"
gadget up --serial "a:b"
expect_eq "bad serial exit status" "$?" 1
gadget up --bogus
expect_eq "unknown option exit status" "$?" 2
gadget sideways
expect_eq "unknown command exit status" "$?" 2
is_empty_dir "$T/cfg/usb_gadget" || fail "refused commands left files behind"

# --- where the descriptor comes from -------------------------------------------
fresh_tree
mkdir -p "$T/share"
"$TOOL" --size 64 --out "$T/share/hid-report-descriptor-64.bin"
EMASK_HID_DESCRIPTOR_TOOL="" EMASK_SHARE_DIR=$T/share "$SCRIPT" up --speed full --serial X >"$T/out" 2>&1
expect_eq "installed descriptor exit status" "$?" 0
cmp -s "$G/functions/hid.usb0/report_desc" "$T/share/hid-report-descriptor-64.bin" || fail "installed descriptor not used"
gadget down

fresh_tree
EMASK_HID_DESCRIPTOR_TOOL="" EMASK_SHARE_DIR=$T/share PATH=/usr/bin:/bin "$SCRIPT" up --serial X >"$T/out" 2>&1
expect_eq "no descriptor exit status" "$?" 1
expect_contains "no descriptor" "$(out)" "no HID report descriptor: install $T/share/hid-report-descriptor-1024.bin"
is_empty_dir "$T/cfg/usb_gadget" || fail "no descriptor: files left behind"

printf 'garbage that is not a descriptor' >"$T/share/hid-report-descriptor-1024.bin"
EMASK_HID_DESCRIPTOR_TOOL="" EMASK_SHARE_DIR=$T/share "$SCRIPT" up --serial X >"$T/out" 2>&1
expect_eq "bad descriptor exit status" "$?" 1
expect_contains "bad descriptor" "$(out)" "is not an emask one"
is_empty_dir "$T/cfg/usb_gadget" || fail "bad descriptor: files left behind"

# --- a failure half-way through up removes what it built -------------------------
fresh_tree
mkdir -p "$T/bin"
printf '#!/bin/sh\necho "ln: Operation not permitted" >&2\nexit 1\n' >"$T/bin/ln"
chmod +x "$T/bin/ln"
PATH=$T/bin:$PATH "$SCRIPT" up --serial X >"$T/out" 2>&1
expect_eq "failed link exit status" "$?" 1
expect_contains "failed link" "$(out)" "cannot link functions/hid.usb0 into configs/c.1/hid.usb0"
is_empty_dir "$T/cfg/usb_gadget" || fail "a failed up left $(ls -A "$T/cfg/usb_gadget")"

if [ "$failures" -ne 0 ]; then
    printf '%d check(s) failed\n' "$failures" >&2
    exit 1
fi
printf 'emask-gadget: all checks passed\n'
