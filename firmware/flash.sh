#!/bin/sh
# flash.sh PORT HEX - write the image through the Mega's bootloader (avrdude -c wiring), with a
# clear message instead of a hang when no board answers: avrdude 7 loops at 100 % CPU after
# "cannot open port", so the port is checked first and the run is bounded by `timeout`.
port="$1"
hex="$2"
limit="${FLASH_TIMEOUT:-60}"

seen() { ls /dev/ttyACM* /dev/ttyUSB* 2>/dev/null | tr '\n' ' '; }

if ! command -v avrdude >/dev/null 2>&1; then
    echo "flash: avrdude is not installed (apt-get install avrdude, or run make deps)" >&2
    exit 2
fi
if [ ! -e "$port" ]; then
    others="$(seen)"
    echo "flash: no serial port $port. Plug the Mega in by USB and pass its port:" \
         "make flash PORT=/dev/ttyACM0 (ports seen now: ${others:-none})" >&2
    exit 2
fi
if [ ! -r "$port" ] || [ ! -w "$port" ]; then
    echo "flash: no permission to open $port. Add yourself to its group:" \
         "sudo usermod -aG $(stat -c %G "$port" 2>/dev/null || echo dialout) $(id -un)," \
         "then log in again" >&2
    exit 2
fi
timeout "$limit" avrdude -c wiring -p m2560 -b 115200 -P "$port" -D -U "flash:w:$hex:i"
rc=$?
if [ "$rc" -eq 124 ]; then
    echo "flash: avrdude gave no result within $limit s. Check that $port is the Mega" \
         "(not another board), that no other program holds it (MAVProxy, megafc telemetry," \
         "a serial monitor), and press the board's reset button just before flashing so" \
         "the bootloader answers." >&2
    exit 1
elif [ "$rc" -ne 0 ]; then
    echo "flash: avrdude failed (exit $rc). If it could not reach the bootloader, press" \
         "the board's reset button just before flashing and close other programs on $port." >&2
    exit 1
fi
