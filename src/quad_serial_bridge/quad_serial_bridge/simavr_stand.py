"""
Run the compiled Uno firmware in simavr and read back its frames, pulses and resets.

The C harness firmware/simavr_stand/simavr_stand.c links Debian's libsimavr: an ATmega328P at
16 MHz executes the real quad_stand.elf (the same build that is flashed), its UART carries
the bytes of a schedule in at 115200 baud and the firmware's bytes out, its ESC pins D4..D7
are traced edge by edge, and an optional simulated MPU6050 answers on the I2C bus.
`run_firmware` returns everything as a `SimRun` with times in seconds of simulated time.
"""
from dataclasses import dataclass, field
from pathlib import Path
import shutil
import subprocess

from quad_serial_bridge import protocol as P

F_CPU_HZ = 16_000_000
PKG_ROOT = Path(__file__).resolve().parents[1]
FIRMWARE_DIR = PKG_ROOT / 'firmware' / 'quad_stand'
HARNESS_SOURCE = PKG_ROOT / 'firmware' / 'simavr_stand' / 'simavr_stand.c'


@dataclass
class SimRun:
    """What the simulated board did: frames out, ESC pulses, resets, register writes."""

    frames: list = field(default_factory=list)       # (t_s of its first byte, decoded message)
    pulses: dict = field(default_factory=dict)       # pin 0..3 -> [(t_rise_s, width_us)]
    resets: list = field(default_factory=list)       # t_s of every reset after power-up
    wdtcsr: list = field(default_factory=list)       # (t_s, WDTCSR value) on change
    mpu_writes: list = field(default_factory=list)   # (t_s, register, value)
    delivered: list = field(default_factory=list)    # t_s the last byte of schedule line i
    end_s: float = 0.0                               # reached the board's UART
    cpu_state: int = -1
    crc_errors: int = 0

    def messages(self, kind, t0=0.0, t1=float('inf')):
        """Return [(t_s, message)] of one message class sent in [t0, t1)."""
        return [(t, m) for t, m in self.frames if isinstance(m, kind) and t0 <= t < t1]

    def pulse_widths(self, pin, t0=0.0, t1=float('inf')):
        """Return the widths [us] of the pulses on `pin` rising in [t0, t1)."""
        return [w for t, w in self.pulses.get(pin, []) if t0 <= t < t1]


def _require(tool, what):
    if not shutil.which(tool):
        raise RuntimeError(f'{tool} is missing: install {what} (scripts/apt-packages.txt).')


def build_firmware(objdir):
    """Build quad_stand with arduino-mk into `objdir` and return the path of its .elf."""
    _require('avr-gcc', 'gcc-avr, avr-libc and arduino-mk')
    run = subprocess.run(['make', '-C', str(FIRMWARE_DIR), f'OBJDIR={objdir}'],
                         capture_output=True, text=True, timeout=600)
    if run.returncode != 0:
        raise RuntimeError('the firmware did not build: ' + run.stderr[-2000:])
    return Path(objdir) / 'quad_stand.elf'


def build_harness(outdir):
    """Compile the simavr harness against libsimavr into `outdir`; return the executable."""
    _require('gcc', 'build-essential')
    if not Path('/usr/include/simavr/sim_avr.h').exists():
        raise RuntimeError('the simavr headers are missing: install libsimavr-dev '
                           '(scripts/apt-packages.txt).')
    exe = Path(outdir) / 'simavr_stand'
    subprocess.run(['gcc', '-std=gnu99', '-O2', '-Wall', '-Wextra', '-Werror',
                    '-I/usr/include/simavr', str(HARNESS_SOURCE), '-o', str(exe),
                    '-lsimavr', '-lm'], check=True, capture_output=True, text=True)
    return exe


def command_schedule(t0_s, t1_s, esc_us, arm, seq0=0, period_s=0.02):
    """Return [(t_s, frame bytes)] of COMMAND frames every `period_s` in [t0_s, t1_s)."""
    out, k = [], 0
    while t0_s + k * period_s < t1_s - 1e-12:
        out.append((t0_s + k * period_s, P.encode(P.Command(tuple(esc_us), arm),
                                                  (seq0 + k) % 256)))
        k += 1
    return out


def run_firmware(harness, elf, duration_s, schedule=(), mpu_tilt_rad=None, mpu_off_s=None,
                 i2c_stuck_s=None, timeout_s=600, kill_s=None, vbat_mv=None,
                 mpu_wobble_lsb=None, eeprom_in=None, eeprom_out=None, ack_until_s=None):
    """
    Run `elf` for `duration_s` of simulated time and return a `SimRun`.

    schedule: [(t_s, bytes)] written to the board's RX line (queued at 115200 baud);
    mpu_tilt_rad: (roll, pitch) of a simulated MPU6050 at rest, None for no sensor;
    mpu_off_s: time the sensor stops answering; i2c_stuck_s: (t0, t1) of a stuck I2C bus;
    kill_s: time the kill input D2 is pulled to ground; vbat_mv: the voltage on A0 [mV];
    mpu_wobble_lsb: a +-A LSB square wave on the gyro (a moving stand); eeprom_in/eeprom_out:
    files of the 1 KB EEPROM loaded before power-up / written at the end; every COMMAND of
    the schedule acknowledges the firmware's last telemetry frame (a PC that receives it),
    from ack_until_s on the last one before it (a PC that stopped receiving telemetry).
    """
    args = [str(harness), str(elf), f'{duration_s * 1e3:.3f}']
    if mpu_tilt_rad is not None:
        args += ['--mpu', repr(float(mpu_tilt_rad[0])), repr(float(mpu_tilt_rad[1]))]
    if mpu_off_s is not None:
        args += ['--mpu-off-ms', f'{mpu_off_s * 1e3:.3f}']
    if i2c_stuck_s is not None:
        args += ['--i2c-stuck-ms', f'{i2c_stuck_s[0] * 1e3:.3f}', f'{i2c_stuck_s[1] * 1e3:.3f}']
    for flag, value in (('--kill-ms', None if kill_s is None else kill_s * 1e3),
                        ('--vbat-mv', vbat_mv), ('--mpu-wobble-lsb', mpu_wobble_lsb),
                        ('--ack-until-ms', None if ack_until_s is None else ack_until_s * 1e3),
                        ('--eeprom-in', eeprom_in), ('--eeprom-out', eeprom_out)):
        if value is not None:
            args += [flag, str(int(value)) if flag == '--mpu-wobble-lsb' else (
                f'{value:.3f}' if isinstance(value, float) else str(value))]
    lines = [f'{round(t * 1e6)} {bytes(data).hex()}' for t, data in schedule]
    run = subprocess.run(args, input='\n'.join(lines) + '\n', capture_output=True, text=True,
                         timeout=timeout_s)
    if run.returncode not in (0, 3):
        raise RuntimeError(f'simavr_stand failed ({run.returncode}): {run.stderr[-2000:]}')
    return parse_record(run.stdout)


def parse_record(text):
    """Turn the harness's record (see simavr_stand.c) into a `SimRun`."""
    sim = SimRun(pulses={pin: [] for pin in range(4)})
    parser = P.Parser()
    byte_times = []
    for line in text.splitlines():
        f = line.split()
        if not f:
            continue
        tag = f[0]
        if tag == 'U':
            byte_times.append(int(f[1]) / F_CPU_HZ)
            for frame in parser.feed(bytes([int(f[2], 16)])):
                msg = P.decode(frame)
                if msg is not None:   # stamped when the firmware began writing it
                    sim.frames.append((byte_times[-P.OVERHEAD - len(frame.payload)], msg))
        elif tag == 'E':
            rise, fall = int(f[2]), int(f[3])
            sim.pulses[int(f[1])].append((rise / F_CPU_HZ, (fall - rise) * 1e6 / F_CPU_HZ))
        elif tag == 'I':
            sim.delivered.append(int(f[1]) / F_CPU_HZ)
        elif tag == 'R':
            if int(f[1]) > 0:
                sim.resets.append(int(f[1]) / F_CPU_HZ)
        elif tag == 'D':
            sim.wdtcsr.append((int(f[1]) / F_CPU_HZ, int(f[2], 16)))
        elif tag == 'C':
            sim.mpu_writes.append((int(f[1]) / F_CPU_HZ, int(f[2], 16), int(f[3], 16)))
        elif tag == 'Z':
            sim.end_s = int(f[1]) / F_CPU_HZ
            sim.cpu_state = int(f[2])
    sim.crc_errors = parser.crc_errors
    return sim
