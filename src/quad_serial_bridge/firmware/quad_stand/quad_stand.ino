// quad_stand: Arduino Uno firmware of the 3-DoF quadrotor stand (paper Section 4, Fig. 6).
//
// MPU6050 over I2C -> complementary-filter attitude (200 Hz) -> telemetry at 50 Hz over
// the serial link (115200 baud, docs/serial_protocol.md); commands back -> four ESC pulses
// generated with Timer1 output compare (no Servo library in Debian's core).
//
// Safety: boots disarmed with every ESC at the stop pulse; arms only on a 0 -> 1 edge of the
// command's arm flag, with the IMU working and all four pulses at or below ESC_ARM_MAX_US;
// a comms watchdog outputs the stop pulse and latches disarmed when no valid command arrives
// for COMMS_TIMEOUT_US (re-arming needs a new edge; its pulse half lives in the Timer1
// interrupt, so it also stops the motors while the loop hangs); an IMU read failure disarms; the AVR
// hardware watchdog resets the board if the loop hangs (e.g. a stuck I2C bus).
#include <Arduino.h>
#include <Wire.h>
#include <avr/interrupt.h>
#include <avr/wdt.h>
#include <math.h>
#include "qproto.h"

#define FW_MAJOR 1
#define FW_MINOR 0
#define TELEMETRY_HZ 50
#define TELEMETRY_PERIOD_US (1000000UL / TELEMETRY_HZ)
#define IMU_PERIOD_US 5000UL          // 200 Hz estimator
#define COMMS_TIMEOUT_US 100000UL     // 100 ms without a valid command -> stop, latch
#define IMU_RETRY_US 500000UL

// ESC outputs: D4..D7 (PORTD bits 4..7) = esc1..esc4, motor order of Eqs. (3)-(6).
// 400 Hz refresh: the loop is 50 Hz, so a 50 Hz refresh would add up to one more sample of
// hold delay; 400 Hz (2.5 ms period, pulses up to 2 ms) keeps that under 2.5 ms and is
// accepted by the usual 30 A ESCs (BLHeli, SimonK). Set ESC_PERIOD_US 20000 for 50 Hz-only ESCs.
#define ESC_PERIOD_US 2500U
#define ESC_MIN_US 1000U
#define ESC_MAX_US 2000U
#define ESC_STOP_US 1000U
#define ESC_ARM_MAX_US 1100U
#define ESC_MASK 0xF0
// The comms watchdog also runs in the Timer1 interrupt, so it holds even when the loop hangs
// (until the hardware watchdog resets the board): a period starting COMMS_TIMEOUT_PERIODS or
// more periods after the last valid command outputs the stop pulse, i.e. the pins carry the
// stop pulse no later than COMMS_TIMEOUT_US after that command.
#define COMMS_TIMEOUT_PERIODS (COMMS_TIMEOUT_US / ESC_PERIOD_US)

// MPU6050 registers and scales (+-500 deg/s, +-4 g, DLPF 44 Hz).
#define MPU_ADDR 0x68
#define GYRO_RAD_S_PER_LSB (3.14159265f / 180.0f / 65.5f)
#define COMPLEMENTARY_TAU_S 0.5f

static const uint8_t ESC_BIT[4] = {_BV(4), _BV(5), _BV(6), _BV(7)};

// Reset cause: read before the bootloader's value is lost; disable the watchdog early,
// since after a watchdog reset it stays on at its shortest period.
uint8_t mcusr_at_boot __attribute__((section(".noinit")));
void read_reset_cause(void) __attribute__((naked, used, section(".init3")));
void read_reset_cause(void)
{
  mcusr_at_boot = MCUSR;
  MCUSR = 0;
  wdt_disable();
}

// ---- ESC pulse generation (Timer1, CTC, 0.5 us ticks) ----------------------------------
static volatile uint16_t esc_pending_ticks[4];
static uint16_t fall_ticks[4];
static uint8_t fall_mask[4];
static uint8_t n_fall, i_fall;
static uint16_t esc_out_us[4];
static volatile uint8_t periods_since_cmd = 255;   // ESC periods begun since the last command

ISR(TIMER1_COMPA_vect)
{
  // Period start: every output high, then schedule the falling edges in time order.
  uint16_t t[4];
  uint8_t m[4], i, j, stale;
  PORTD |= ESC_MASK;
  if (periods_since_cmd < 255) {
    periods_since_cmd++;
  }
  stale = periods_since_cmd >= COMMS_TIMEOUT_PERIODS;
  for (i = 0; i < 4; i++) {
    uint16_t v = stale ? 2 * ESC_STOP_US : esc_pending_ticks[i];
    uint8_t b = ESC_BIT[i];
    for (j = i; j > 0 && t[j - 1] > v; j--) {
      t[j] = t[j - 1];
      m[j] = m[j - 1];
    }
    t[j] = v;
    m[j] = b;
  }
  n_fall = 0;
  for (i = 0; i < 4; i++) {
    if (n_fall && fall_ticks[n_fall - 1] == t[i]) {
      fall_mask[n_fall - 1] |= m[i];
    } else {
      fall_ticks[n_fall] = t[i];
      fall_mask[n_fall] = m[i];
      n_fall++;
    }
  }
  i_fall = 0;
  OCR1B = fall_ticks[0];
  TIFR1 = _BV(OCF1B);
}

ISR(TIMER1_COMPB_vect)
{
  // Edges closer than ~4 us to the one being served are cleared now, not missed.
  do {
    PORTD &= (uint8_t)~fall_mask[i_fall];
    i_fall++;
  } while (i_fall < n_fall && fall_ticks[i_fall] <= TCNT1 + 8);
  OCR1B = (i_fall < n_fall) ? fall_ticks[i_fall] : 0xFFFF;
}

static void esc_begin(void)
{
  uint8_t i;
  PORTD &= (uint8_t)~ESC_MASK;
  DDRD |= ESC_MASK;
  for (i = 0; i < 4; i++) {
    esc_pending_ticks[i] = 2 * ESC_STOP_US;
    esc_out_us[i] = ESC_STOP_US;
  }
  TCCR1A = 0;
  TCCR1B = _BV(WGM12) | _BV(CS11);   // CTC on OCR1A, clk/8 = 2 MHz
  OCR1A = 2 * ESC_PERIOD_US - 1;
  OCR1B = 0xFFFF;
  TCNT1 = 0;
  TIMSK1 = _BV(OCIE1A) | _BV(OCIE1B);
}

static void esc_set(const uint16_t us[4])
{
  uint16_t ticks[4];
  uint8_t i;
  for (i = 0; i < 4; i++) {
    uint16_t v = us[i] < ESC_MIN_US ? ESC_MIN_US : (us[i] > ESC_MAX_US ? ESC_MAX_US : us[i]);
    esc_out_us[i] = v;
    ticks[i] = (uint16_t)(2 * v);
  }
  cli();
  for (i = 0; i < 4; i++) {
    esc_pending_ticks[i] = ticks[i];
  }
  sei();
}

static void esc_stop(void)
{
  static const uint16_t stop[4] = {ESC_STOP_US, ESC_STOP_US, ESC_STOP_US, ESC_STOP_US};
  esc_set(stop);
}

// ---- IMU and attitude ---------------------------------------------------------------------
static uint8_t imu_ok;
static float roll, pitch, yaw;           // [rad]
static float rate[3], gyro_bias[3];      // body rates p, q, r [rad/s]

static uint8_t mpu_write(uint8_t reg, uint8_t value)
{
  Wire.beginTransmission(MPU_ADDR);
  Wire.write(reg);
  Wire.write(value);
  return Wire.endTransmission() == 0;
}

static uint8_t mpu_read(int16_t raw[7])
{
  uint8_t i;
  Wire.beginTransmission(MPU_ADDR);
  Wire.write(0x3B);
  if (Wire.endTransmission(false) != 0 || Wire.requestFrom(MPU_ADDR, 14) != 14) {
    return 0;
  }
  for (i = 0; i < 7; i++) {
    uint8_t hi = Wire.read();
    raw[i] = (int16_t)((hi << 8) | Wire.read());
  }
  return 1;
}

static uint8_t mpu_begin(void)
{
  int16_t raw[7];
  float sum[3] = {0, 0, 0};
  uint8_t i, k;
  if (!(mpu_write(0x6B, 0x01) && mpu_write(0x1A, 0x03) && mpu_write(0x1B, 0x08) &&
        mpu_write(0x1C, 0x08) && mpu_write(0x19, 0x04))) {
    return 0;
  }
  // Gyro bias from 100 samples at rest (the stand is disarmed at boot).
  for (k = 0; k < 100; k++) {
    wdt_reset();
    delay(3);
    if (!mpu_read(raw)) {
      return 0;
    }
    for (i = 0; i < 3; i++) {
      sum[i] += raw[4 + i];
    }
  }
  for (i = 0; i < 3; i++) {
    gyro_bias[i] = sum[i] / 100.0f;
  }
  roll = atan2f((float)raw[1], (float)raw[2]);
  pitch = atan2f(-(float)raw[0], sqrtf((float)raw[1] * raw[1] + (float)raw[2] * raw[2]));
  yaw = 0.0f;
  return 1;
}

static uint8_t imu_update(float dt)
{
  int16_t raw[7];
  uint8_t i;
  if (!mpu_read(raw)) {
    return 0;
  }
  for (i = 0; i < 3; i++) {
    rate[i] = ((float)raw[4 + i] - gyro_bias[i]) * GYRO_RAD_S_PER_LSB;
  }
  float ax = raw[0], ay = raw[1], az = raw[2];
  float sr = sinf(roll), cr = cosf(roll), cp = cosf(pitch), tp = tanf(pitch);
  // Euler rates from body rates (ZYX), then blend with the accelerometer's tilt.
  float roll_dot = rate[0] + tp * (rate[1] * sr + rate[2] * cr);
  float pitch_dot = rate[1] * cr - rate[2] * sr;
  float yaw_dot = (rate[1] * sr + rate[2] * cr) / cp;
  float a = COMPLEMENTARY_TAU_S / (COMPLEMENTARY_TAU_S + dt);
  roll = a * (roll + roll_dot * dt) + (1.0f - a) * atan2f(ay, az);
  pitch = a * (pitch + pitch_dot * dt) + (1.0f - a) * atan2f(-ax, sqrtf(ay * ay + az * az));
  yaw += yaw_dot * dt;   // no magnetometer: yaw is the integrated gyro (drifts)
  if (yaw > (float)M_PI) {
    yaw -= 2.0f * (float)M_PI;
  } else if (yaw <= -(float)M_PI) {
    yaw += 2.0f * (float)M_PI;
  }
  return 1;
}

// ---- link and safety state ------------------------------------------------------------------
static qp_parser parser;
static uint8_t tx_seq, cmd_seq;
static uint8_t armed, arm_ready, link_timeout = 1, wd_tripped;
static uint32_t last_cmd_us, last_imu_us, last_tx_us, last_imu_try_us;

static void send_frame(uint8_t type, const uint8_t *payload, uint8_t len)
{
  uint8_t frame[QP_MAX_FRAME];
  uint8_t n = qp_encode(type, tx_seq++, payload, len, frame);
  Serial.write(frame, n);
}

static void disarm(void)
{
  armed = 0;
  esc_stop();
}

static void comms_timeout_check(uint32_t now)
{
  if (now - last_cmd_us > COMMS_TIMEOUT_US) {
    link_timeout = 1;
    arm_ready = 0;
    if (armed) {
      wd_tripped = 1;
      disarm();
    }
  }
}

static void handle_command(const qp_command *c, uint8_t seq, uint32_t now)
{
  uint8_t i, low = 1;
  // A command that ends a gap of more than COMMS_TIMEOUT_US (e.g. buffered while the loop was
  // stalled) first latches the trip: it must not resume the motors without a new arm edge.
  comms_timeout_check(now);
  periods_since_cmd = 0;
  last_cmd_us = now;
  link_timeout = 0;
  cmd_seq = seq;
  if (!(c->flags & QP_CMD_ARM)) {
    disarm();
    arm_ready = 1;           // an arm flag of 0 seen: the next 1 is an arming edge
    return;
  }
  if (!armed) {
    for (i = 0; i < 4; i++) {
      low = low && c->esc_us[i] <= ESC_ARM_MAX_US;
    }
    if (!(arm_ready && imu_ok && low)) {
      arm_ready = 0;         // refused: needs a fresh 0 -> 1 edge
      return;
    }
    armed = 1;
    wd_tripped = 0;
  }
  esc_set(c->esc_us);
}

static void send_telemetry(uint32_t now)
{
  qp_telemetry t;
  uint8_t payload[QP_TELEMETRY_LEN], i;
  t.t_us = now;
  t.att[0] = (int16_t)lroundf(roll * 1e4f);
  t.att[1] = (int16_t)lroundf(pitch * 1e4f);
  t.att[2] = (int16_t)lroundf(yaw * 1e4f);
  for (i = 0; i < 3; i++) {
    float r = rate[i] * 1e3f;
    t.rate[i] = (int16_t)(r > 32767.0f ? 32767 : (r < -32768.0f ? -32768 : lroundf(r)));
  }
  t.flags = (uint8_t)((armed ? QP_FLAG_ARMED : 0) | (imu_ok ? QP_FLAG_IMU_OK : 0) |
                      (link_timeout ? QP_FLAG_LINK_TIMEOUT : 0) |
                      (wd_tripped ? QP_FLAG_WD_TRIPPED : 0) |
                      ((mcusr_at_boot & _BV(WDRF)) ? QP_FLAG_HW_RESET : 0));
  t.cmd_seq = cmd_seq;
  for (i = 0; i < 4; i++) {
    t.esc_us[i] = esc_out_us[i];
  }
  qp_pack_telemetry(&t, payload);
  send_frame(QP_TYPE_TELEMETRY, payload, QP_TELEMETRY_LEN);
}

void setup()
{
  uint8_t payload[QP_HELLO_LEN];
  qp_hello hello = {QP_PROTOCOL_VERSION, FW_MAJOR, FW_MINOR, mcusr_at_boot, TELEMETRY_HZ};
  esc_begin();               // stop pulse from the first period on
  Serial.begin(115200);
  qp_parser_init(&parser);
  qp_pack_hello(&hello, payload);
  send_frame(QP_TYPE_HELLO, payload, QP_HELLO_LEN);
  wdt_enable(WDTO_120MS);
  Wire.begin();
  Wire.setClock(400000);
  imu_ok = mpu_begin();
  last_imu_us = last_tx_us = last_imu_try_us = micros();
  last_cmd_us = last_tx_us - COMMS_TIMEOUT_US;
}

void loop()
{
  uint32_t now;
  wdt_reset();
  while (Serial.available() > 0) {
    qp_parser_push(&parser, (uint8_t)Serial.read());
    while (qp_parser_next(&parser)) {
      qp_command c;
      if (parser.type == QP_TYPE_COMMAND && qp_unpack_command(parser.payload, parser.len, &c)) {
        handle_command(&c, parser.seq, micros());
      }
    }
  }
  now = micros();
  comms_timeout_check(now);
  if (now - last_imu_us >= IMU_PERIOD_US) {
    float dt = (now - last_imu_us) * 1e-6f;
    last_imu_us = now;
    if (imu_ok) {
      imu_ok = imu_update(dt > 0.05f ? 0.05f : dt);
      if (!imu_ok) {
        disarm();
      }
    } else if (now - last_imu_try_us > IMU_RETRY_US) {
      last_imu_try_us = now;
      imu_ok = mpu_begin();
    }
  }
  if (now - last_tx_us >= TELEMETRY_PERIOD_US) {
    last_tx_us += TELEMETRY_PERIOD_US;
    if (now - last_tx_us >= TELEMETRY_PERIOD_US) {
      last_tx_us = now;      // fell behind (IMU retry): do not burst
    }
    send_telemetry(now);
  }
}
