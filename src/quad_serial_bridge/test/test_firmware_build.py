"""The Uno firmware builds with Debian's arduino-mk and fits the ATmega328P (32 KB / 2 KB)."""
from pathlib import Path
import re
import shutil
import subprocess

FIRMWARE = Path(__file__).resolve().parents[1] / 'firmware' / 'quad_stand'
FLASH_BYTES = 32768 - 512     # the Uno's optiboot takes the top 512 bytes
RAM_BYTES = 2048


def _sizes(elf):
    out = subprocess.run(['avr-size', '--mcu=atmega328p', '-C', '--format=avr', str(elf)],
                         capture_output=True, text=True, check=True).stdout
    program = int(re.search(r'Program:\s+(\d+) bytes', out).group(1))
    data = int(re.search(r'Data:\s+(\d+) bytes', out).group(1))
    return program, data


def test_firmware_builds_and_fits(tmp_path, record_property):
    assert shutil.which('avr-gcc') and Path('/usr/share/arduino/Arduino.mk').exists(), \
        'the AVR toolchain is missing: run `make setup` (scripts/apt-packages.txt).'
    run = subprocess.run(['make', '-C', str(FIRMWARE), f'OBJDIR={tmp_path}'],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    elf = tmp_path / 'quad_stand.elf'
    assert elf.exists() and (tmp_path / 'quad_stand.hex').exists()
    program, data = _sizes(elf)
    record_property('flash_bytes', program)
    record_property('ram_bytes', data)
    print(f'firmware: flash {program} B of 32768 ({100 * program / 32768:.1f} %), '
          f'static RAM {data} B of 2048 ({100 * data / RAM_BYTES:.1f} %)')
    assert program < FLASH_BYTES
    # Leave at least 1 KB of the 2 KB for the stack (float math, Wire, ISRs).
    assert data < RAM_BYTES - 1024
