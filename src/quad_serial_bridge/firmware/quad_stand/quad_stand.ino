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
//
// Before propellers spin (docs/stand_setup.md): the Timer1 interrupt decides every pulse from
// one output mode (stop, armed, ESC calibration high), so no other path reaches a flight or
// maximum pulse; armed, a spin-up ramp limits the pulses from the stop pulse upwards over
// ramp_ms; a kill input (D2 pulled to ground) latches the stop pulse until the next reset,
// sampled in the same interrupt; ESC throttle-range calibration, gyro and level calibration
// (EEPROM, version + CRC) and the battery sense are driven by REQUEST frames, each with its
// own 16-bit id (a repeated id is answered again, not run again). The ESC calibration's
// maximum pulse holds only while the PC's commands acknowledge (tel_seq) a telemetry frame
// sent in the last 100 ms: a PC that lost the telemetry cannot keep it at full pulse.
#include <Arduino.h>
#include <Wire.h>
#include <avr/eeprom.h>
#include <avr/interrupt.h>
#include <avr/wdt.h>
#include <math.h>
#include "qcal.h"
#include "qproto.h"

#define FW_MAJOR 1
#define FW_MINOR 2
#define TELEMETRY_HZ 50
#define TELEMETRY_PERIOD_US (1000000UL / TELEMETRY_HZ)
#define IMU_PERIOD_US 5000UL          // 200 Hz estimator
#define COMMS_TIMEOUT_US 100000UL     // 100 ms without a valid command -> stop, latch
#define ACK_TIMEOUT_US 100000UL       // ESC calibration: the PC acked no telemetry for 100 ms
#define TEL_HISTORY 8                 // telemetry frames (SEQ, time) an ack is looked up in
#define IMU_RETRY_US 500000UL
#define STATUS_EVERY 10               // a STATUS frame every 10th telemetry frame (5 Hz)
#define RAMP_DEFAULT_MS 1000U         // spin-up: stop -> max pulse ceiling in 1 s after arming
#define ESC_CAL_WINDOW_MS 60000UL     // ESC calibration only within 60 s of boot, never armed
#define ESC_CAL_HIGH_MAX_MS 30000UL   // max pulse held at most 30 s waiting for the tones
#define ESC_CAL_LOW_MS 4000UL         // min pulse held 4 s, then back to disarmed
#define CAL_SAMPLES 200               // 1 s of IMU samples at 200 Hz per calibration
#define GYRO_STILL_LSB 200            // stillness: gyro spread <= 3 deg/s on every axis
#define ACCEL_STILL_LSB 400           // and accelerometer spread <= 0.05 g
#define KILL_BIT _BV(2)               // D2 (PIND bit 2): to ground = kill (internal pull-up)
#define KILL_SAMPLES 2                // two consecutive low samples (5 ms) latch the kill
#define VBAT_UV_PER_COUNT 19697UL     // A0 through 10k/3.3k: 5 V / 1023 * 13.3 / 3.3 [uV]
#define VBAT_PERIOD_US 100000UL
#define EEPROM_CAL_ADDR 0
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
#define OUT_STOP 0                    // output modes of the Timer1 interrupt
#define OUT_ARMED 1
#define OUT_CAL_HIGH 2
#define RAMP_START_Q4 (2U * ESC_STOP_US * 16U)   // ramp ceiling in 1/16 timer ticks
#define RAMP_TOP_Q4 (2U * ESC_MAX_US * 16U)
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
static volatile uint8_t periods_since_cmd = 255;   // ESC periods begun since the last command
static volatile uint8_t out_mode = OUT_STOP;        // set by the loop, obeyed here
static volatile uint8_t killed;                     // latched until reset
static uint8_t kill_low;
static volatile uint16_t ramp_q4 = RAMP_START_Q4;   // spin-up ceiling [ticks * 16]
static volatile uint16_t ramp_step_q4;
static volatile uint16_t esc_applied_ticks[4];      // what this period outputs

ISR(TIMER1_COMPA_vect)
{
  // Period start: every output high, then schedule the falling edges in time order. The
  // width of each pulse is decided here from out_mode: kill and comms watchdog first, then
  // the spin-up ramp; only OUT_CAL_HIGH gives the maximum pulse without arming.
  uint16_t t[4], ceiling = 2 * ESC_STOP_US;
  uint8_t m[4], i, j, mode;
  PORTD |= ESC_MASK;
  if (periods_since_cmd < 255) {
    periods_since_cmd++;
  }
  if (PIND & KILL_BIT) {
    kill_low = 0;
  } else if (++kill_low >= KILL_SAMPLES) {
    kill_low = KILL_SAMPLES;
    killed = 1;
  }
  mode = (killed || periods_since_cmd >= COMMS_TIMEOUT_PERIODS) ? OUT_STOP : out_mode;
  if (mode == OUT_ARMED) {
    ceiling = ramp_q4 >> 4;
    ramp_q4 = (ramp_q4 < RAMP_TOP_Q4 - ramp_step_q4) ? ramp_q4 + ramp_step_q4 : RAMP_TOP_Q4;
  }
  for (i = 0; i < 4; i++) {
    uint16_t v = 2 * ESC_STOP_US;
    uint8_t b = ESC_BIT[i];
    if (mode == OUT_ARMED) {
      v = esc_pending_ticks[i] < ceiling ? esc_pending_ticks[i] : ceiling;
    } else if (mode == OUT_CAL_HIGH) {
      v = 2 * ESC_MAX_US;
    }
    esc_applied_ticks[i] = v;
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
  DDRD &= (uint8_t)~KILL_BIT;         // kill input with the internal pull-up
  PORTD |= KILL_BIT;
  for (i = 0; i < 4; i++) {
    esc_pending_ticks[i] = 2 * ESC_STOP_US;
    esc_applied_ticks[i] = 2 * ESC_STOP_US;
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
  out_mode = OUT_STOP;
  esc_set(stop);
}

static void set_ramp_ms(uint16_t ms)
{
  uint16_t step = (uint16_t)((uint32_t)(RAMP_TOP_Q4 - RAMP_START_Q4) * ESC_PERIOD_US /
                             ((uint32_t)ms * 1000UL));
  cli();
  ramp_step_q4 = step ? step : 1;
  sei();
}

static void esc_arm(void)
{
  // The ramp starts at the stop pulse on every arming: no host can skip it.
  cli();
  ramp_q4 = RAMP_START_Q4;
  out_mode = OUT_ARMED;
  sei();
}

// ---- IMU and attitude ---------------------------------------------------------------------
static uint8_t imu_ok;
static float roll, pitch, yaw;           // [rad]
static float rate[3];                    // body rates p, q, r [rad/s]
static qc_record cal;                    // bias (sensor axes), trim, orientation in use
static uint8_t cal_status;               // QP_ST_CAL_STORED | QP_ST_CAL_CORRUPT
static qc_still still;                   // the running calibration window
static uint8_t cal_running;              // 0, QP_REQ_GYRO_CAL or QP_REQ_LEVEL_CAL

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

// Raw sample -> accel in body axes [LSB] and gyro in sensor axes [LSB] (bias not removed).
static void imu_axes(const int16_t raw[7], int16_t acc[3], int16_t gyro[3])
{
  uint8_t i;
  for (i = 0; i < 3; i++) {
    acc[i] = raw[i];
    gyro[i] = raw[4 + i];
  }
  qc_orient(cal.orientation, acc);
}

static void tilt_from_accel(const int16_t acc[3], float *r, float *p)
{
  float ax = acc[0], ay = acc[1], az = acc[2];
  *r = atan2f(ay, az);
  *p = atan2f(-ax, sqrtf(ay * ay + az * az));
}

static uint8_t mpu_begin(void)
{
  int16_t raw[7], acc[3], gyro[3];
  uint8_t i, k;
  if (!(mpu_write(0x6B, 0x01) && mpu_write(0x1A, 0x03) && mpu_write(0x1B, 0x08) &&
        mpu_write(0x1C, 0x08) && mpu_write(0x19, 0x04))) {
    return 0;
  }
  // Gyro bias from 100 samples at rest (the stand is disarmed at boot), unless a stored
  // calibration holds one; a stand that moves meanwhile is refused (retried every 0.5 s).
  qc_still_reset(&still);
  for (k = 0; k < 100; k++) {
    wdt_reset();
    delay(3);
    if (!mpu_read(raw)) {
      return 0;
    }
    imu_axes(raw, acc, gyro);
    qc_still_add(&still, acc, gyro);
  }
  if (!(cal.valid & QC_VALID_GYRO)) {
    if (!qc_still_ok(&still, GYRO_STILL_LSB, ACCEL_STILL_LSB)) {
      return 0;
    }
    for (i = 0; i < 3; i++) {
      cal.gyro_bias[i] = qc_still_mean(&still, 3 + i);
    }
  }
  tilt_from_accel(acc, &roll, &pitch);
  yaw = 0.0f;
  return 1;
}

static uint8_t imu_update(float dt)
{
  int16_t raw[7], acc[3], gyro[3];
  uint8_t i;
  if (!mpu_read(raw)) {
    return 0;
  }
  imu_axes(raw, acc, gyro);
  if (cal_running) {
    qc_still_add(&still, acc, gyro);
  }
  for (i = 0; i < 3; i++) {
    int32_t g = (int32_t)gyro[i] - cal.gyro_bias[i];
    gyro[i] = (int16_t)(g > 32767 ? 32767 : (g < -32768 ? -32768 : g));
  }
  qc_orient(cal.orientation, gyro);
  for (i = 0; i < 3; i++) {
    rate[i] = gyro[i] * GYRO_RAD_S_PER_LSB;
  }
  float acc_roll, acc_pitch;
  tilt_from_accel(acc, &acc_roll, &acc_pitch);
  float sr = sinf(roll), cr = cosf(roll), cp = cosf(pitch), tp = tanf(pitch);
  // Euler rates from body rates (ZYX), then blend with the accelerometer's tilt.
  float roll_dot = rate[0] + tp * (rate[1] * sr + rate[2] * cr);
  float pitch_dot = rate[1] * cr - rate[2] * sr;
  float yaw_dot = (rate[1] * sr + rate[2] * cr) / cp;
  float a = COMPLEMENTARY_TAU_S / (COMPLEMENTARY_TAU_S + dt);
  roll = a * (roll + roll_dot * dt) + (1.0f - a) * acc_roll;
  pitch = a * (pitch + pitch_dot * dt) + (1.0f - a) * acc_pitch;
  yaw += yaw_dot * dt;   // no magnetometer: yaw is the integrated gyro (drifts)
  if (yaw > (float)M_PI) {
    yaw -= 2.0f * (float)M_PI;
  } else if (yaw <= -(float)M_PI) {
    yaw += 2.0f * (float)M_PI;
  }
  return 1;
}

// ---- calibration record in EEPROM -------------------------------------------------------------
static void cal_load(void)
{
  uint8_t buf[QC_RECORD_LEN];
  uint8_t r;
  eeprom_read_block(buf, (const void *)EEPROM_CAL_ADDR, QC_RECORD_LEN);
  r = qc_unpack(buf, &cal);
  cal_status = r == QC_OK ? QP_ST_CAL_STORED : (r == QC_EMPTY ? 0 : QP_ST_CAL_CORRUPT);
  if (r != QC_OK) {
    memset(&cal, 0, sizeof cal);
  }
}

static uint8_t cal_save(void)
{
  uint8_t buf[QC_RECORD_LEN], back[QC_RECORD_LEN];
  qc_pack(&cal, buf);
  eeprom_update_block(buf, (void *)EEPROM_CAL_ADDR, QC_RECORD_LEN);
  eeprom_read_block(back, (const void *)EEPROM_CAL_ADDR, QC_RECORD_LEN);
  if (memcmp(buf, back, QC_RECORD_LEN) != 0) {
    return QP_RES_EEPROM;
  }
  cal_status = QP_ST_CAL_STORED;
  return QP_RES_OK;
}

static void cal_erase(void)
{
  uint8_t i;
  for (i = 0; i < QC_RECORD_LEN; i++) {
    eeprom_update_byte((uint8_t *)(EEPROM_CAL_ADDR + i), 0xFF);
  }
  cal.valid = 0;
  cal.orientation = 0;
  cal.trim[0] = cal.trim[1] = 0;   // the boot bias stays until the next boot
  cal_status = 0;
}

// Called when CAL_SAMPLES samples were collected: stillness check, result, EEPROM.
static uint8_t cal_finish(uint8_t kind)
{
  uint8_t i;
  if (!qc_still_ok(&still, GYRO_STILL_LSB, ACCEL_STILL_LSB)) {
    return QP_RES_MOVING;
  }
  if (kind == QP_REQ_GYRO_CAL) {
    for (i = 0; i < 3; i++) {
      cal.gyro_bias[i] = qc_still_mean(&still, 3 + i);
    }
    cal.valid |= QC_VALID_GYRO;
  } else {
    int16_t acc[3];
    float r, p;
    for (i = 0; i < 3; i++) {
      acc[i] = qc_still_mean(&still, i);
    }
    tilt_from_accel(acc, &r, &p);
    cal.trim[0] = (int16_t)lroundf(r * 1e4f);
    cal.trim[1] = (int16_t)lroundf(p * 1e4f);
    cal.valid |= QC_VALID_LEVEL;
  }
  return cal_save();
}

// ---- link and safety state ------------------------------------------------------------------
static qp_parser parser;
static uint8_t tx_seq, cmd_seq;
static uint8_t armed, arm_ready, link_timeout = 1, wd_tripped, ever_armed;
static uint32_t last_cmd_us, last_imu_us, last_tx_us, last_imu_try_us, last_vbat_us;
static uint8_t run_mode = QP_MODE_FLIGHT, n_tel;
static uint32_t mode_since_ms;
static uint8_t req_code, req_result = QP_RES_OK;
static uint16_t req_id;                  // 0 until the first REQUEST (the PC never uses 0)
static uint16_t ramp_ms = RAMP_DEFAULT_MS, vbat_min_mv, vbat_mv;
// The COMMAND frame acknowledges the last telemetry frame the PC received (its SEQ): the
// ESC calibration's maximum pulse holds only while the PC sees the board (ACK_TIMEOUT_US).
static uint8_t tel_hist_seq[TEL_HISTORY], tel_hist_i;
static uint32_t tel_hist_us[TEL_HISTORY], last_ack_us;

static void send_frame(uint8_t type, const uint8_t *payload, uint8_t len)
{
  uint8_t frame[QP_MAX_FRAME];
  uint8_t n = qp_encode(type, tx_seq++, payload, len, frame);
  Serial.write(frame, n);
}

static void send_status(void)
{
  qp_status st;
  uint8_t payload[QP_STATUS_LEN], i;
  st.mode = cal_running ? QP_MODE_IMU_CAL : run_mode;
  st.status = (uint8_t)((killed ? QP_ST_KILLED : 0) | cal_status |
                        ((cal.valid & QC_VALID_GYRO) ? QP_ST_GYRO_CAL : 0) |
                        ((cal.valid & QC_VALID_LEVEL) ? QP_ST_LEVEL_CAL : 0) |
                        ((armed && ramp_q4 < RAMP_TOP_Q4) ? QP_ST_RAMPING : 0) |
                        (ever_armed ? QP_ST_EVER_ARMED : 0) |
                        (vbat_min_mv ? QP_ST_BATTERY : 0));
  st.req_id = req_id;
  st.req_code = req_code;
  st.req_result = req_result;
  st.orientation = cal.orientation;
  st.ramp_ms = ramp_ms;
  st.vbat_mv = vbat_min_mv ? vbat_mv : 0;
  st.vbat_min_mv = vbat_min_mv;
  for (i = 0; i < 3; i++) {
    st.gyro_bias[i] = (int16_t)lroundf(cal.gyro_bias[i] * (GYRO_RAD_S_PER_LSB * 1e4f));
  }
  st.trim[0] = cal.trim[0];
  st.trim[1] = cal.trim[1];
  qp_pack_status(&st, payload);
  send_frame(QP_TYPE_STATUS, payload, QP_STATUS_LEN);
}

static void disarm(void)
{
  armed = 0;
  esc_stop();
}

static void end_mode(uint8_t result)
{
  // Leave ESC calibration: stop pulse, disarmed (the mode's result goes in the STATUS).
  if (run_mode != QP_MODE_FLIGHT) {
    run_mode = QP_MODE_FLIGHT;
    esc_stop();
    if (req_code == QP_REQ_ESC_CAL_START || req_code == QP_REQ_ESC_CAL_LOW) {
      req_result = result;
    }
    send_status();
  }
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
    end_mode(QP_RES_TIMEOUT);   // the comms watchdog also ends an ESC calibration
  }
}

static void ack_telemetry(uint8_t seq)
{
  // The newest send time of a telemetry frame the PC says it received.
  uint8_t i;
  for (i = 0; i < TEL_HISTORY; i++) {
    if (tel_hist_seq[i] == seq && (int32_t)(tel_hist_us[i] - last_ack_us) > 0) {
      last_ack_us = tel_hist_us[i];
    }
  }
}

static void handle_command(const qp_command *c, uint8_t seq, uint32_t now)
{
  uint8_t i, low = 1;
  ack_telemetry(c->tel_seq);
  // A command that ends a gap of more than COMMS_TIMEOUT_US (e.g. buffered while the loop was
  // stalled) first latches the trip: it must not resume the motors without a new arm edge.
  comms_timeout_check(now);
  periods_since_cmd = 0;
  last_cmd_us = now;
  link_timeout = 0;
  cmd_seq = seq;
  if (run_mode != QP_MODE_FLIGHT) {
    arm_ready = 0;           // ESC calibration: commands only keep the link alive
    return;
  }
  if (!(c->flags & QP_CMD_ARM)) {
    disarm();
    arm_ready = 1;           // an arm flag of 0 seen: the next 1 is an arming edge
    return;
  }
  if (!armed) {
    for (i = 0; i < 4; i++) {
      low = low && c->esc_us[i] <= ESC_ARM_MAX_US;
    }
    if (!(arm_ready && imu_ok && low && !killed && !cal_running &&
          !(vbat_min_mv && vbat_mv < vbat_min_mv))) {
      arm_ready = 0;         // refused: needs a fresh 0 -> 1 edge
      return;
    }
    armed = 1;
    ever_armed = 1;
    wd_tripped = 0;
    esc_set(c->esc_us);
    esc_arm();
    return;
  }
  esc_set(c->esc_us);
}

static uint8_t request_esc_cal(const qp_request *r, uint32_t now_ms)
{
  if (r->code == QP_REQ_ESC_CAL_START) {
    if (r->arg != QP_PROPS_OFF) {
      return QP_RES_NO_TOKEN;
    }
    if (armed || ever_armed) {
      return QP_RES_ARMED;
    }
    if (killed) {
      return QP_RES_KILLED;
    }
    if (now_ms > ESC_CAL_WINDOW_MS) {
      return QP_RES_WINDOW;
    }
    if (link_timeout) {
      return QP_RES_LINK;
    }
    if (run_mode != QP_MODE_FLIGHT || cal_running) {
      return QP_RES_WRONG_MODE;
    }
    run_mode = QP_MODE_ESC_CAL_HIGH;
    mode_since_ms = now_ms;
    last_ack_us = micros();    // the PC that asked saw the board just now
    out_mode = OUT_CAL_HIGH;
    return QP_RES_BUSY;
  }
  if (r->code == QP_REQ_ESC_CAL_LOW) {
    if (run_mode != QP_MODE_ESC_CAL_HIGH) {
      return QP_RES_WRONG_MODE;
    }
    run_mode = QP_MODE_ESC_CAL_LOW;
    mode_since_ms = now_ms;
    out_mode = OUT_STOP;       // the minimum pulse is the stop pulse
    return QP_RES_BUSY;
  }
  if (run_mode == QP_MODE_FLIGHT) {   // QP_REQ_ESC_CAL_ABORT
    return QP_RES_WRONG_MODE;
  }
  run_mode = QP_MODE_FLIGHT;
  esc_stop();
  return QP_RES_OK;
}

static uint8_t request_imu(const qp_request *r)
{
  if (armed) {
    return QP_RES_ARMED;
  }
  if (cal_running || run_mode != QP_MODE_FLIGHT) {
    return QP_RES_WRONG_MODE;
  }
  if (r->code == QP_REQ_CLEAR_CAL) {
    cal_erase();
    return QP_RES_OK;
  }
  if (r->code == QP_REQ_ORIENTATION) {
    if (r->arg >= QC_ORIENTATIONS) {
      return QP_RES_BAD_ARG;
    }
    cal.orientation = r->arg;
    cal.valid &= (uint8_t)~QC_VALID_LEVEL;   // a level trim of another mounting is wrong
    cal.trim[0] = cal.trim[1] = 0;
    return cal_save();
  }
  if (!imu_ok) {
    return QP_RES_NO_IMU;
  }
  qc_still_reset(&still);
  cal_running = r->code;
  return QP_RES_BUSY;
}

static void handle_request(const qp_request *r, uint32_t now_ms)
{
  uint8_t res = QP_RES_OK;
  if (r->req_id != 0 && r->req_id == req_id) {
    send_status();             // a resend (its answer was lost): answer again, do not re-run
    return;
  }
  if (r->code >= QP_REQ_ESC_CAL_START && r->code <= QP_REQ_ESC_CAL_ABORT) {
    res = request_esc_cal(r, now_ms);
  } else if (r->code >= QP_REQ_GYRO_CAL && r->code <= QP_REQ_CLEAR_CAL) {
    res = request_imu(r);
  } else if (r->code == QP_REQ_RAMP_MS) {
    if (r->value < QP_RAMP_MIN_MS || r->value > QP_RAMP_MAX_MS) {
      res = QP_RES_BAD_ARG;
    } else if (armed) {
      res = QP_RES_ARMED;
    } else {
      ramp_ms = r->value;
      set_ramp_ms(ramp_ms);
    }
  } else if (r->code == QP_REQ_BATTERY) {
    vbat_min_mv = r->value;
    last_vbat_us = micros() - VBAT_PERIOD_US;
  } else if (r->code != QP_REQ_STATUS) {
    res = QP_RES_UNKNOWN;
  }
  req_id = r->req_id;
  req_code = r->code;
  req_result = res;
  send_status();
}

static void modes_update(uint32_t now_ms)
{
  if (killed && armed) {
    disarm();
  }
  if (killed) {
    end_mode(QP_RES_KILLED);
  }
  if (run_mode != QP_MODE_FLIGHT && micros() - last_ack_us > ACK_TIMEOUT_US) {
    end_mode(QP_RES_NO_TELEMETRY);   // the PC is blind: no maximum pulse it cannot watch
  }
  if (run_mode == QP_MODE_ESC_CAL_HIGH && now_ms - mode_since_ms > ESC_CAL_HIGH_MAX_MS) {
    end_mode(QP_RES_TIMEOUT);
  } else if (run_mode == QP_MODE_ESC_CAL_LOW && now_ms - mode_since_ms > ESC_CAL_LOW_MS) {
    end_mode(QP_RES_OK);
  }
  if (cal_running && still.n >= CAL_SAMPLES) {
    uint8_t kind = cal_running;
    cal_running = 0;
    req_result = cal_finish(kind);
    send_status();
  }
}

static void battery_update(uint32_t now)
{
  if (vbat_min_mv && now - last_vbat_us >= VBAT_PERIOD_US) {
    last_vbat_us = now;
    vbat_mv = (uint16_t)((uint32_t)analogRead(A0) * VBAT_UV_PER_COUNT / 1000UL);
  }
}

static void send_telemetry(uint32_t now)
{
  qp_telemetry t;
  uint8_t payload[QP_TELEMETRY_LEN], i;
  uint16_t applied[4];
  uint8_t level = (cal.valid & QC_VALID_LEVEL) != 0;
  t.t_us = now;
  t.att[0] = (int16_t)lroundf(roll * 1e4f - (level ? cal.trim[0] : 0));
  t.att[1] = (int16_t)lroundf(pitch * 1e4f - (level ? cal.trim[1] : 0));
  t.att[2] = (int16_t)lroundf(yaw * 1e4f);
  for (i = 0; i < 3; i++) {
    float r = rate[i] * 1e3f;
    t.rate[i] = (int16_t)(r > 32767.0f ? 32767 : (r < -32768.0f ? -32768 : lroundf(r)));
  }
  t.flags = (uint8_t)((armed ? QP_FLAG_ARMED : 0) | (imu_ok ? QP_FLAG_IMU_OK : 0) |
                      (link_timeout ? QP_FLAG_LINK_TIMEOUT : 0) |
                      (wd_tripped ? QP_FLAG_WD_TRIPPED : 0) |
                      ((mcusr_at_boot & _BV(WDRF)) ? QP_FLAG_HW_RESET : 0) |
                      (killed ? QP_FLAG_KILLED : 0) |
                      (run_mode != QP_MODE_FLIGHT ? QP_FLAG_ESC_CAL : 0) |
                      ((cal_status & QP_ST_CAL_STORED) ? QP_FLAG_IMU_CAL : 0));
  t.cmd_seq = cmd_seq;
  cli();
  for (i = 0; i < 4; i++) {
    applied[i] = esc_applied_ticks[i];
  }
  sei();
  for (i = 0; i < 4; i++) {
    t.esc_us[i] = applied[i] / 2;   // what the pins carry this period
  }
  tel_hist_seq[tel_hist_i] = tx_seq;  // the SEQ send_frame gives it
  tel_hist_us[tel_hist_i] = now;
  tel_hist_i = (uint8_t)((tel_hist_i + 1) % TEL_HISTORY);
  qp_pack_telemetry(&t, payload);
  send_frame(QP_TYPE_TELEMETRY, payload, QP_TELEMETRY_LEN);
}

void setup()
{
  uint8_t payload[QP_HELLO_LEN];
  qp_hello hello = {QP_PROTOCOL_VERSION, FW_MAJOR, FW_MINOR, mcusr_at_boot, TELEMETRY_HZ};
  set_ramp_ms(RAMP_DEFAULT_MS);
  esc_begin();               // stop pulse from the first period on
  Serial.begin(115200);
  qp_parser_init(&parser);
  qp_pack_hello(&hello, payload);
  send_frame(QP_TYPE_HELLO, payload, QP_HELLO_LEN);
  cal_load();
  send_status();             // calibration state right after HELLO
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
      qp_request r;
      if (parser.type == QP_TYPE_COMMAND && qp_unpack_command(parser.payload, parser.len, &c)) {
        handle_command(&c, parser.seq, micros());
      } else if (parser.type == QP_TYPE_REQUEST &&
                 qp_unpack_request(parser.payload, parser.len, &r)) {
        handle_request(&r, millis());
      }
    }
  }
  now = micros();
  comms_timeout_check(now);
  modes_update(millis());
  battery_update(now);
  if (now - last_imu_us >= IMU_PERIOD_US) {
    float dt = (now - last_imu_us) * 1e-6f;
    last_imu_us = now;
    if (imu_ok) {
      imu_ok = imu_update(dt > 0.05f ? 0.05f : dt);
      if (!imu_ok) {
        disarm();
        if (cal_running) {
          cal_running = 0;
          req_result = QP_RES_NO_IMU;   // the calibration ends without a result
          send_status();
        }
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
    if (++n_tel >= STATUS_EVERY) {
      n_tel = 0;
      send_status();
    }
  }
}
