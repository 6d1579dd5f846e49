/* simavr_stand: run the compiled stand firmware (quad_stand.elf) in simavr, an ATmega328P at
 * 16 MHz, and record what it does on its pins, for quad_serial_bridge/simavr_stand.py.
 *
 *   simavr_stand FIRMWARE.elf DURATION_MS [--mpu ROLL_RAD PITCH_RAD] [--mpu-off-ms T]
 *                [--i2c-stuck-ms T0 T1] [--kill-ms T] [--vbat-mv MV]
 *                [--mpu-wobble-lsb A] [--eeprom-in F] [--eeprom-out F]
 *                [--ack-until-ms T] < schedule
 *
 * schedule (stdin), one line per burst of bytes the PC writes to the board:
 *   <t_us> <hex bytes>      written onto the board's RX line from t_us on, at 115200 baud 8N1
 *                           (one byte every 86.8 us, queued behind any earlier burst)
 * record (stdout), times in CPU cycles (16 per microsecond):
 *   U <cycle> <byte>        a byte the firmware wrote to its UART (hex)
 *   I <cycle> <line>        the last byte of schedule line <line> (0-based) was handed to the UART
 *   E <pin> <rise> <fall>   one pulse on ESC output <pin> (0..3 = D4..D7 = esc1..esc4)
 *   D <cycle> <wdtcsr>      WDTCSR changed (hex), sampled every 100 us
 *   C <cycle> <reg> <val>   the firmware wrote an MPU6050 register (hex)
 *   R <cycle>               the MCU was reset (the AVR watchdog, or power-up at cycle 0)
 *   Z <cycle> <state>       end of the run and simavr's CPU state
 *
 * The simulated MPU6050 (--mpu) sits at I2C address 0x68, at rest at the given tilt: the
 * accelerometer reads gravity (+-4 g, 8192 LSB/g) as Eq. (1)'s ZYX angles give it, the gyro a
 * constant bias (+-500 deg/s, 65.5 LSB per deg/s). --mpu-off-ms makes it stop answering (NACK),
 * a disconnected sensor. --i2c-stuck-ms withholds the TWI interrupt between T0 and T1, so an
 * I2C transfer started then never completes, as with a slave holding SDA low: the firmware's
 * loop hangs and only the AVR hardware watchdog gets it out.
 * --kill-ms pulls the kill input D2 to ground from T on (until the end; it is held high
 * before, as the firmware's pull-up would). --vbat-mv sets the voltage on A0 (the battery
 * divider's output). --mpu-wobble-lsb adds a square wave of +-A LSB (toggling every 2 ms) to
 * every gyro axis: a stand that moves. --eeprom-in loads the 1 KB EEPROM from a file before
 * power-up, --eeprom-out writes it at the end (as the board keeps it across power cycles).
 * The telemetry ack (protocol 3): every COMMAND frame of the schedule gets, as it goes onto the
 * wire, the SEQ of the last telemetry frame the firmware wrote (CRC recomputed), as a PC that
 * receives the telemetry would send; from --ack-until-ms T on the ack stays at the last frame
 * written before T (the PC stopped receiving telemetry, its commands still arrive).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <avr_adc.h>
#include <avr_eeprom.h>
#include <avr_ioport.h>
#include <avr_twi.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_irq.h>

#define F_CPU_HZ 16000000u
#define CYCLES_PER_US (F_CPU_HZ / 1000000u)
#define WIRE_BAUD 115200.0
#define TWI_VECTOR_NUM 24          /* TWI_vect on the ATmega328P */
#define WDTCSR_ADDR 0x60
#define MPU_ADDR7 0x68
#define ESC_PINS 4
#define KILL_PIN 2                 /* D2 */
#define PIND_ADDR 0x29
#define EEPROM_BYTES 1024

typedef struct {
  avr_cycle_count_t at;
  uint8_t *bytes;
  int n;
} burst_t;

static avr_t *avr;
static burst_t *bursts;
static int n_bursts, i_burst, i_byte;
static double next_byte_cycle;
static avr_irq_t *uart_in;
static avr_cycle_count_t rise[ESC_PINS];
static int high[ESC_PINS];
static uint8_t last_wdtcsr = 0xFF;
static void (*mcu_reset)(struct avr_t *);
static int was_reset;
/* Absolute cycles of the scheduled faults (0: none); simavr drops every cycle timer at a reset,
 * so they are registered again after each one. */
static avr_cycle_count_t at_mpu_off, at_stuck0, at_stuck1, at_kill;
static int mpu_wobble_lsb;
static double vbat_mv = -1;
/* The telemetry ack: the SEQ of the firmware's last telemetry frame, frozen from ack_until. */
static avr_cycle_count_t ack_until = ~(avr_cycle_count_t)0;
static int out_n, out_type, out_len, out_skip;
static uint8_t out_seq, ack_seq;

#define TYPE_TELEMETRY 0x01
#define TYPE_COMMAND 0x02
#define COMMAND_FRAME_LEN 17

static uint16_t crc16(const uint8_t *data, int n)
{
  uint16_t crc = 0xFFFF;
  int i, b;
  for (i = 0; i < n; i++) {
    crc ^= (uint16_t)data[i] << 8;
    for (b = 0; b < 8; b++) {
      crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x1021) : (uint16_t)(crc << 1);
    }
  }
  return crc;
}

/* Follow the firmware's frames byte by byte (sync, LEN, TYPE, SEQ): note telemetry SEQs. */
static void track_output(uint8_t byte)
{
  if (out_skip > 0) {
    out_skip--;                      /* payload and CRC of the frame being written */
  } else if (out_n == 0) {
    out_n = byte == 0xA5;
  } else if (out_n == 1) {
    out_n = byte == 0x5A ? 2 : (byte == 0xA5);
  } else if (out_n == 2) {
    out_len = byte;
    out_n = 3;
  } else if (out_n == 3) {
    out_type = byte;
    out_n = 4;
  } else {
    out_seq = byte;
    if (out_type == TYPE_TELEMETRY && avr->cycle < ack_until) {
      ack_seq = out_seq;
    }
    out_skip = out_len + 2;
    out_n = 0;
  }
}

/* A COMMAND frame about to go onto the wire acknowledges the last telemetry frame. */
static void ack_command(uint8_t *frame, int n)
{
  uint16_t crc;
  if (n != COMMAND_FRAME_LEN || frame[0] != 0xA5 || frame[1] != 0x5A || frame[3] != TYPE_COMMAND
      || crc16(frame + 2, n - 4) != (uint16_t)(frame[n - 2] | (frame[n - 1] << 8))) {
    return;                          /* not a valid command (a test's corrupted one stays so) */
  }
  frame[14] = ack_seq;
  crc = crc16(frame + 2, n - 4);
  frame[n - 2] = (uint8_t)(crc & 0xFF);
  frame[n - 1] = (uint8_t)(crc >> 8);
}

/* ---- simulated MPU6050 ------------------------------------------------------------------ */
static struct {
  int present, selected, have_reg, wobble;
  uint8_t reg;
  uint8_t regs[128];
  avr_irq_t *bus_in;
} mpu;

static void mpu_fill(double roll, double pitch)
{
  const double lsb_per_g = 8192.0;
  int16_t v[7];
  int i;
  v[0] = (int16_t)lround(-sin(pitch) * lsb_per_g);
  v[1] = (int16_t)lround(sin(roll) * cos(pitch) * lsb_per_g);
  v[2] = (int16_t)lround(cos(roll) * cos(pitch) * lsb_per_g);
  v[3] = 0;                          /* temperature: not used by the firmware */
  v[4] = 30;                         /* gyro bias [LSB]: the firmware must remove it */
  v[5] = -20;
  v[6] = 12;
  for (i = 0; i < 7; i++) {
    mpu.regs[0x3B + 2 * i] = (uint8_t)((uint16_t)v[i] >> 8);
    mpu.regs[0x3C + 2 * i] = (uint8_t)(v[i] & 0xFF);
  }
  mpu.regs[0x75] = MPU_ADDR7;        /* WHO_AM_I */
}

static void mpu_bus(struct avr_irq_t *irq, uint32_t value, void *param)
{
  avr_twi_msg_irq_t m;
  (void)irq;
  (void)param;
  m.u.v = value;
  if (m.u.twi.msg & TWI_COND_STOP) {
    mpu.selected = 0;
  }
  if (m.u.twi.msg & TWI_COND_START) {
    /* the sensor latches its output registers for a burst read, as the real one does */
    mpu.wobble = ((avr->cycle / (2000 * CYCLES_PER_US)) & 1) ? mpu_wobble_lsb : -mpu_wobble_lsb;
    mpu.selected = mpu.present && (m.u.twi.addr >> 1) == MPU_ADDR7;
    if (mpu.selected) {
      if (!(m.u.twi.addr & 1)) {
        mpu.have_reg = 0;            /* a write: its first byte is the register pointer */
      }
      avr_raise_irq(mpu.bus_in, avr_twi_irq_msg(TWI_COND_ACK, m.u.twi.addr, 1));
    }
    return;
  }
  if (!mpu.selected) {
    return;
  }
  if (m.u.twi.msg & TWI_COND_WRITE) {
    if (!mpu.have_reg) {
      mpu.reg = m.u.twi.data & 0x7F;
      mpu.have_reg = 1;
    } else {
      printf("C %llu %02x %02x\n", (unsigned long long)avr->cycle, mpu.reg, m.u.twi.data);
      mpu.regs[mpu.reg] = m.u.twi.data;
      mpu.reg = (mpu.reg + 1) & 0x7F;
    }
    avr_raise_irq(mpu.bus_in, avr_twi_irq_msg(TWI_COND_ACK, m.u.twi.addr, 1));
  } else if (m.u.twi.msg & TWI_COND_READ) {
    uint8_t value = mpu.regs[mpu.reg];
    if (mpu_wobble_lsb && mpu.reg >= 0x43 && mpu.reg <= 0x48) {
      /* gyro registers: bias +- A, the sign flipping every 2 ms */
      int k = (mpu.reg - 0x43) / 2;
      int16_t v = (int16_t)((mpu.regs[0x43 + 2 * k] << 8) | mpu.regs[0x44 + 2 * k]);
      v = (int16_t)(v + mpu.wobble);
      value = (mpu.reg & 1) ? (uint8_t)((uint16_t)v >> 8) : (uint8_t)(v & 0xFF);
    }
    avr_raise_irq(mpu.bus_in, avr_twi_irq_msg(TWI_COND_READ, m.u.twi.addr, value));
    mpu.reg = (mpu.reg + 1) & 0x7F;
  }
}

static avr_cycle_count_t mpu_off(struct avr_t *a, avr_cycle_count_t when, void *param)
{
  (void)a;
  (void)param;
  (void)when;
  mpu.present = 0;
  mpu.selected = 0;
  return 0;
}

/* ---- kill input and battery voltage --------------------------------------------------- */
/* simavr copies the whole PORTD value into PIND at every PORTD write (the ESC edges), which
 * would let the pull-up win over the switch: once pulled, the pin is cleared again after each. */
static int kill_active;

static void kill_hold(struct avr_irq_t *irq, uint32_t value, void *param)
{
  (void)irq;
  (void)value;
  (void)param;
  if (kill_active) {
    avr->data[PIND_ADDR] &= (uint8_t)~(1u << KILL_PIN);
  }
}

static avr_cycle_count_t kill_pull(struct avr_t *a, avr_cycle_count_t when, void *param)
{
  (void)when;
  kill_active = param != NULL;
  avr_raise_irq(avr_io_getirq(a, AVR_IOCTL_IOPORT_GETIRQ('D'), KILL_PIN), param ? 0 : 1);
  kill_hold(NULL, 0, NULL);
  return 0;
}

static void set_inputs(void)
{
  kill_pull(avr, 0, at_kill && avr->cycle >= at_kill ? (void *)1 : NULL);
  if (vbat_mv >= 0) {
    avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0), (uint32_t)vbat_mv);
  }
}

/* ---- stuck I2C bus: the TWI interrupt is never taken ------------------------------------ */
static avr_int_vector_t *twi_vector;
static uint8_t twi_enable_mask;

static avr_cycle_count_t i2c_stick(struct avr_t *a, avr_cycle_count_t when, void *param)
{
  (void)a;
  (void)when;
  twi_vector->enable.mask = param ? 0 : twi_enable_mask;
  return 0;
}

/* ---- UART, pins, watchdog register ------------------------------------------------------ */
static void uart_out(struct avr_irq_t *irq, uint32_t value, void *param)
{
  (void)irq;
  (void)param;
  printf("U %llu %02x\n", (unsigned long long)avr->cycle, value & 0xFF);
  track_output((uint8_t)value);
}

static avr_cycle_count_t feed_wire(struct avr_t *a, avr_cycle_count_t when, void *param)
{
  const double cycles_per_byte = F_CPU_HZ * 10.0 / WIRE_BAUD;
  (void)param;
  if (i_burst >= n_bursts) {
    return 0;
  }
  if (a->cycle < bursts[i_burst].at) {
    next_byte_cycle = (double)bursts[i_burst].at;
    return bursts[i_burst].at;
  }
  if (i_byte == 0) {
    ack_command(bursts[i_burst].bytes, bursts[i_burst].n);
  }
  avr_raise_irq(uart_in, bursts[i_burst].bytes[i_byte]);
  if (++i_byte == bursts[i_burst].n) {
    printf("I %llu %d\n", (unsigned long long)a->cycle, i_burst);
    i_byte = 0;
    i_burst++;
  }
  next_byte_cycle += cycles_per_byte;
  if (i_burst < n_bursts && next_byte_cycle < (double)bursts[i_burst].at) {
    next_byte_cycle = (double)bursts[i_burst].at;
  }
  return next_byte_cycle > when ? (avr_cycle_count_t)next_byte_cycle : when + 1;
}

static void esc_pin(struct avr_irq_t *irq, uint32_t value, void *param)
{
  int pin = (int)(intptr_t)param;
  (void)irq;
  if (value && !high[pin]) {
    rise[pin] = avr->cycle;
    high[pin] = 1;
  } else if (!value && high[pin]) {
    printf("E %d %llu %llu\n", pin, (unsigned long long)rise[pin],
           (unsigned long long)avr->cycle);
    high[pin] = 0;
  }
}

static avr_cycle_count_t sample_wdtcsr(struct avr_t *a, avr_cycle_count_t when, void *param)
{
  (void)param;
  if (a->data[WDTCSR_ADDR] != last_wdtcsr) {
    last_wdtcsr = a->data[WDTCSR_ADDR];
    printf("D %llu %02x\n", (unsigned long long)a->cycle, last_wdtcsr);
  }
  return when + 100 * CYCLES_PER_US;
}

static void on_reset(struct avr_t *a)
{
  int i;
  printf("R %llu\n", (unsigned long long)a->cycle);
  was_reset = 1;
  for (i = 0; i < ESC_PINS; i++) {
    high[i] = 0;                     /* pins float during reset: no pulse spans it */
  }
  if (mcu_reset) {
    mcu_reset(a);
  }
}

static void register_at(avr_cycle_count_t at, avr_cycle_timer_t timer, void *param)
{
  if (at > avr->cycle) {
    avr_cycle_timer_register(avr, at - avr->cycle, timer, param);
  }
}

static void register_timers(void)
{
  set_inputs();
  if (at_kill) {
    register_at(at_kill, kill_pull, (void *)1);
  }
  if (at_mpu_off) {
    register_at(at_mpu_off, mpu_off, NULL);
  }
  if (at_stuck0) {
    register_at(at_stuck0, i2c_stick, (void *)1);
    register_at(at_stuck1, i2c_stick, NULL);
  }
  if (i_burst < n_bursts) {
    if (next_byte_cycle < (double)avr->cycle + 1) {
      next_byte_cycle = (double)avr->cycle + 1;
    }
    register_at((avr_cycle_count_t)next_byte_cycle, feed_wire, NULL);
  }
  avr_cycle_timer_register(avr, 1, sample_wdtcsr, NULL);
}

/* ---- set-up ------------------------------------------------------------------------------ */
static void read_schedule(void)
{
  char line[4096];
  int cap = 0;
  while (fgets(line, sizeof line, stdin)) {
    unsigned long long t_us;
    char hex[4000];
    int k, n;
    if (sscanf(line, "%llu %3999s", &t_us, hex) != 2) {
      continue;
    }
    if (n_bursts == cap) {
      cap = cap ? 2 * cap : 256;
      bursts = realloc(bursts, (size_t)cap * sizeof *bursts);
    }
    n = (int)strlen(hex) / 2;
    bursts[n_bursts].at = t_us * CYCLES_PER_US;
    bursts[n_bursts].n = n;
    bursts[n_bursts].bytes = malloc((size_t)n + 1);
    for (k = 0; k < n; k++) {
      unsigned v;
      sscanf(hex + 2 * k, "%2x", &v);
      bursts[n_bursts].bytes[k] = (uint8_t)v;
    }
    if (n > 0) {
      n_bursts++;
    }
  }
}

static void usage(void)
{
  fprintf(stderr, "usage: simavr_stand FIRMWARE.elf DURATION_MS [--mpu ROLL_RAD PITCH_RAD] "
                  "[--mpu-off-ms T] [--i2c-stuck-ms T0 T1] [--kill-ms T] [--vbat-mv MV] "
                  "[--mpu-wobble-lsb A] [--eeprom-in F] [--eeprom-out F] [--ack-until-ms T] "
                  "< schedule\n");
  exit(2);
}

int main(int argc, char **argv)
{
  elf_firmware_t fw;
  double duration_ms, mpu_off_ms = -1, stuck0 = -1, stuck1 = -1, roll = 0, pitch = 0;
  double kill_ms = -1;
  const char *eeprom_in = NULL, *eeprom_out = NULL;
  uint8_t eeprom[EEPROM_BYTES];
  avr_cycle_count_t end;
  uint32_t uart_flags = 0;
  int i, state = cpu_Running;

  if (argc < 3) {
    usage();
  }
  duration_ms = atof(argv[2]);
  for (i = 3; i < argc; i++) {
    if (!strcmp(argv[i], "--mpu") && i + 2 < argc) {
      mpu.present = 1;
      roll = atof(argv[++i]);
      pitch = atof(argv[++i]);
    } else if (!strcmp(argv[i], "--mpu-off-ms") && i + 1 < argc) {
      mpu_off_ms = atof(argv[++i]);
    } else if (!strcmp(argv[i], "--i2c-stuck-ms") && i + 2 < argc) {
      stuck0 = atof(argv[++i]);
      stuck1 = atof(argv[++i]);
    } else if (!strcmp(argv[i], "--kill-ms") && i + 1 < argc) {
      kill_ms = atof(argv[++i]);
    } else if (!strcmp(argv[i], "--vbat-mv") && i + 1 < argc) {
      vbat_mv = atof(argv[++i]);
    } else if (!strcmp(argv[i], "--mpu-wobble-lsb") && i + 1 < argc) {
      mpu_wobble_lsb = atoi(argv[++i]);
    } else if (!strcmp(argv[i], "--eeprom-in") && i + 1 < argc) {
      eeprom_in = argv[++i];
    } else if (!strcmp(argv[i], "--eeprom-out") && i + 1 < argc) {
      eeprom_out = argv[++i];
    } else if (!strcmp(argv[i], "--ack-until-ms") && i + 1 < argc) {
      ack_until = (avr_cycle_count_t)(atof(argv[++i]) * 1000.0 * CYCLES_PER_US);
    } else {
      usage();
    }
  }
  setvbuf(stdout, NULL, _IOFBF, 1 << 20);
  memset(&fw, 0, sizeof fw);
  if (elf_read_firmware(argv[1], &fw) != 0) {
    fprintf(stderr, "simavr_stand: cannot read the firmware ELF %s.\n", argv[1]);
    return 1;
  }
  strcpy(fw.mmcu, "atmega328p");
  fw.frequency = F_CPU_HZ;
  avr = avr_make_mcu_by_name(fw.mmcu);
  if (!avr) {
    fprintf(stderr, "simavr_stand: this libsimavr has no atmega328p core.\n");
    return 1;
  }
  avr_init(avr);
  avr_load_firmware(avr, &fw);
  avr->avcc = avr->aref = 5000;     /* the Uno's 5 V: analogRead's reference */
  if (eeprom_in) {
    avr_eeprom_desc_t d = {eeprom, 0, EEPROM_BYTES};
    FILE *f = fopen(eeprom_in, "rb");
    if (!f || fread(eeprom, 1, EEPROM_BYTES, f) != EEPROM_BYTES) {
      fprintf(stderr, "simavr_stand: cannot read %d bytes of EEPROM from %s.\n", EEPROM_BYTES,
              eeprom_in);
      return 1;
    }
    fclose(f);
    avr_ioctl(avr, AVR_IOCTL_EEPROM_SET, &d);
  }
  if (kill_ms >= 0) {
    at_kill = (avr_cycle_count_t)(kill_ms * 1000.0 * CYCLES_PER_US) + 1;
  }
  mcu_reset = avr->reset;
  avr->reset = on_reset;
  printf("R 0\n");
  read_schedule();

  /* Raw bytes, no console echo and no usleep() when the firmware polls the UART. */
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &uart_flags);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          uart_out, NULL);
  uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  for (i = 0; i < ESC_PINS; i++) {
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), IOPORT_IRQ_PIN4 + i),
                            esc_pin, (void *)(intptr_t)i);
  }
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), IOPORT_IRQ_PIN_ALL),
                          kill_hold, NULL);
  mpu_fill(roll, pitch);
  mpu.bus_in = avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT),
                          mpu_bus, NULL);
  if (mpu_off_ms >= 0) {
    at_mpu_off = (avr_cycle_count_t)(mpu_off_ms * 1000.0 * CYCLES_PER_US) + 1;
  }
  if (stuck0 >= 0) {
    for (i = 0; i < 64; i++) {
      if (avr->interrupts.vector[i] && avr->interrupts.vector[i]->vector == TWI_VECTOR_NUM) {
        twi_vector = avr->interrupts.vector[i];
      }
    }
    if (!twi_vector) {
      fprintf(stderr, "simavr_stand: the TWI interrupt vector was not found.\n");
      return 1;
    }
    twi_enable_mask = twi_vector->enable.mask;
    at_stuck0 = (avr_cycle_count_t)(stuck0 * 1000.0 * CYCLES_PER_US) + 1;
    at_stuck1 = (avr_cycle_count_t)(stuck1 * 1000.0 * CYCLES_PER_US) + 1;
  }
  if (n_bursts) {
    next_byte_cycle = (double)bursts[0].at;
  }
  register_timers();

  end = (avr_cycle_count_t)(duration_ms * 1000.0 * CYCLES_PER_US);
  while (avr->cycle < end) {
    state = avr_run(avr);
    if (was_reset) {
      was_reset = 0;
      register_timers();
    }
    if (state == cpu_Done || state == cpu_Crashed) {
      break;
    }
  }
  if (eeprom_out) {
    avr_eeprom_desc_t d = {eeprom, 0, EEPROM_BYTES};
    FILE *f = fopen(eeprom_out, "wb");
    /* simavr's EEPROM ioctls return -1 on success, -2 on a bad argument */
    if (!f || avr_ioctl(avr, AVR_IOCTL_EEPROM_GET, &d) == -2 ||
        fwrite(eeprom, 1, EEPROM_BYTES, f) != EEPROM_BYTES) {
      fprintf(stderr, "simavr_stand: cannot write the EEPROM to %s.\n", eeprom_out);
      return 1;
    }
    fclose(f);
  }
  printf("Z %llu %d\n", (unsigned long long)avr->cycle, state);
  fflush(stdout);
  return state == cpu_Crashed ? 3 : 0;
}
