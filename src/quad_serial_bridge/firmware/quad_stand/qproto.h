/* The stand's serial link protocol in C: framing, CRC-16/CCITT-FALSE, payloads.
 *
 * Spec: docs/serial_protocol.md. Frame: A5 5A | LEN | TYPE | SEQ | PAYLOAD | CRC16 (lo, hi),
 * CRC over LEN..PAYLOAD, all fields little-endian. Plain C99 with no Arduino header, so the
 * same file is compiled into the firmware and, for the test vectors, on the host with gcc.
 */
#ifndef QPROTO_H
#define QPROTO_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define QP_SYNC0 0xA5
#define QP_SYNC1 0x5A
#define QP_HEADER_LEN 5
#define QP_MAX_PAYLOAD 32
#define QP_MAX_FRAME (QP_HEADER_LEN + QP_MAX_PAYLOAD + 2)
#define QP_PROTOCOL_VERSION 3   /* 2: STATUS, REQUEST, flags 5-7; 3: request ids, ack */

#define QP_TYPE_TELEMETRY 0x01
#define QP_TYPE_COMMAND 0x02
#define QP_TYPE_HELLO 0x03
#define QP_TYPE_STATUS 0x04      /* board -> PC, 5 Hz and after each request */
#define QP_TYPE_REQUEST 0x05     /* PC -> board: calibration, motor set-up, settings */
#define QP_TYPE_SIM_RESET 0x10   /* PC -> virtual Arduino only; the firmware ignores it */

#define QP_TELEMETRY_LEN 26
#define QP_COMMAND_LEN 10
#define QP_HELLO_LEN 6
#define QP_SIM_RESET_LEN 0
#define QP_STATUS_LEN 23
#define QP_REQUEST_LEN 6

#define QP_FLAG_ARMED 0x01
#define QP_FLAG_IMU_OK 0x02
#define QP_FLAG_LINK_TIMEOUT 0x04
#define QP_FLAG_WD_TRIPPED 0x08
#define QP_FLAG_HW_RESET 0x10
#define QP_FLAG_KILLED 0x20      /* latched: the hardware kill input was pulled to ground */
#define QP_FLAG_ESC_CAL 0x40     /* ESC throttle-range calibration running */
#define QP_FLAG_IMU_CAL 0x80     /* a stored IMU calibration (EEPROM, CRC ok) is in use */
#define QP_CMD_ARM 0x01

/* STATUS.mode */
#define QP_MODE_FLIGHT 0
#define QP_MODE_ESC_CAL_HIGH 1
#define QP_MODE_ESC_CAL_LOW 2
#define QP_MODE_IMU_CAL 3
/* STATUS.status bits */
#define QP_ST_KILLED 0x01
#define QP_ST_CAL_STORED 0x02    /* an EEPROM record with a valid version and CRC was loaded */
#define QP_ST_CAL_CORRUPT 0x04   /* the EEPROM held a record with a bad CRC or version */
#define QP_ST_GYRO_CAL 0x08      /* gyro bias from a calibration (else from this boot) */
#define QP_ST_LEVEL_CAL 0x10     /* accelerometer level trim in use */
#define QP_ST_RAMPING 0x20       /* armed and the spin-up ramp still limits the pulses */
#define QP_ST_EVER_ARMED 0x40    /* armed since boot: ESC calibration is closed */
#define QP_ST_BATTERY 0x80       /* battery sense enabled (vbat_mv valid) */
/* REQUEST.code */
#define QP_REQ_STATUS 0          /* just send a STATUS */
#define QP_REQ_ESC_CAL_START 1   /* arg must be QP_PROPS_OFF: max pulse until ESC_CAL_LOW */
#define QP_REQ_ESC_CAL_LOW 2     /* the ESCs played their tones: min pulse, then disarmed */
#define QP_REQ_ESC_CAL_ABORT 3
#define QP_REQ_GYRO_CAL 4        /* 1 s stillness-checked gyro bias, saved to EEPROM */
#define QP_REQ_LEVEL_CAL 5       /* 1 s stillness-checked level trim, saved to EEPROM */
#define QP_REQ_ORIENTATION 6     /* arg = orientation 0..7, saved (clears the level trim) */
#define QP_REQ_CLEAR_CAL 7       /* erase the stored calibration */
#define QP_REQ_RAMP_MS 8         /* value = spin-up ramp [ms], QP_RAMP_MIN_MS..QP_RAMP_MAX_MS */
#define QP_REQ_BATTERY 9         /* value = arming floor [mV], 0 = battery sense off */
#define QP_PROPS_OFF 0xA5        /* the "propellers are off" token of ESC_CAL_START */
#define QP_RAMP_MIN_MS 250
#define QP_RAMP_MAX_MS 5000
/* STATUS.req_result */
#define QP_RES_OK 0
#define QP_RES_BUSY 1            /* accepted, running (a STATUS follows when it ends) */
#define QP_RES_ARMED 2
#define QP_RES_WINDOW 3          /* the ESC calibration boot window is closed */
#define QP_RES_NO_TOKEN 4
#define QP_RES_MOVING 5
#define QP_RES_NO_IMU 6
#define QP_RES_BAD_ARG 7
#define QP_RES_WRONG_MODE 8
#define QP_RES_KILLED 9
#define QP_RES_LINK 10           /* no valid command within 100 ms: keep the link alive */
#define QP_RES_EEPROM 11         /* the EEPROM did not read back what was written */
#define QP_RES_TIMEOUT 12        /* a mode ended by its own time limit or the comms watchdog */
#define QP_RES_NO_TELEMETRY 13   /* ESC calibration ended: the PC acknowledged no telemetry */
#define QP_RES_UNKNOWN 255

/* Angles in 1e-4 rad, rates in 1e-3 rad/s, pulse widths in us. */
typedef struct {
  uint32_t t_us;
  int16_t att[3];
  int16_t rate[3];
  uint8_t flags;
  uint8_t cmd_seq;
  uint16_t esc_us[4];
} qp_telemetry;

typedef struct {
  uint16_t esc_us[4];
  uint8_t flags;
  uint8_t tel_seq;              /* SEQ of the last telemetry frame the PC received */
} qp_command;

typedef struct {
  uint8_t protocol;
  uint8_t fw_major;
  uint8_t fw_minor;
  uint8_t reset_flags;
  uint16_t telemetry_hz;
} qp_hello;

typedef struct {
  uint8_t mode;
  uint8_t status;
  uint16_t req_id;              /* id of the last REQUEST handled (the PC's 16-bit counter) */
  uint8_t req_code;
  uint8_t req_result;
  uint8_t orientation;
  uint16_t ramp_ms;
  uint16_t vbat_mv;             /* 0: no battery sense */
  uint16_t vbat_min_mv;         /* the arming floor applied, 0: off */
  int16_t gyro_bias[3];         /* [1e-4 rad/s] */
  int16_t trim[2];              /* level trim roll, pitch [1e-4 rad] */
} qp_status;

typedef struct {
  uint8_t code;
  uint8_t arg;
  uint16_t value;
  uint16_t req_id;              /* echoed in STATUS.req_id; a repeated id is answered, not re-run */
} qp_request;

typedef struct {
  uint8_t buf[QP_MAX_FRAME + 1];
  uint8_t n;
  uint8_t type;                 /* the last frame returned by qp_parser_next */
  uint8_t seq;
  uint8_t len;
  uint8_t payload[QP_MAX_PAYLOAD];
  uint16_t frames_ok;
  uint16_t crc_errors;
  uint16_t bad_length;
} qp_parser;

uint16_t qp_crc16_update(uint16_t crc, uint8_t byte);
uint16_t qp_crc16(const uint8_t *data, uint8_t n);

/* Write one frame into out (at least QP_MAX_FRAME bytes); return its length, 0 if len is too big. */
uint8_t qp_encode(uint8_t type, uint8_t seq, const uint8_t *payload, uint8_t len, uint8_t *out);

void qp_pack_telemetry(const qp_telemetry *t, uint8_t *payload);
void qp_pack_command(const qp_command *c, uint8_t *payload);
void qp_pack_hello(const qp_hello *h, uint8_t *payload);
void qp_pack_status(const qp_status *s, uint8_t *payload);
void qp_pack_request(const qp_request *r, uint8_t *payload);
/* Return 1 and fill *out when len matches the type's payload length, else 0. */
uint8_t qp_unpack_telemetry(const uint8_t *payload, uint8_t len, qp_telemetry *out);
uint8_t qp_unpack_command(const uint8_t *payload, uint8_t len, qp_command *out);
uint8_t qp_unpack_hello(const uint8_t *payload, uint8_t len, qp_hello *out);
uint8_t qp_unpack_status(const uint8_t *payload, uint8_t len, qp_status *out);
uint8_t qp_unpack_request(const uint8_t *payload, uint8_t len, qp_request *out);

void qp_parser_init(qp_parser *p);
/* Append one received byte; then call qp_parser_next until it returns 0. */
void qp_parser_push(qp_parser *p, uint8_t byte);
/* Return 1 when a frame with a valid CRC is available in p->type/seq/len/payload. */
uint8_t qp_parser_next(qp_parser *p);

#ifdef __cplusplus
}
#endif

#endif
