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
#define QP_PROTOCOL_VERSION 1

#define QP_TYPE_TELEMETRY 0x01
#define QP_TYPE_COMMAND 0x02
#define QP_TYPE_HELLO 0x03
#define QP_TYPE_SIM_RESET 0x10   /* PC -> virtual Arduino only; the firmware ignores it */

#define QP_TELEMETRY_LEN 26
#define QP_COMMAND_LEN 9
#define QP_HELLO_LEN 6
#define QP_SIM_RESET_LEN 0

#define QP_FLAG_ARMED 0x01
#define QP_FLAG_IMU_OK 0x02
#define QP_FLAG_LINK_TIMEOUT 0x04
#define QP_FLAG_WD_TRIPPED 0x08
#define QP_FLAG_HW_RESET 0x10
#define QP_CMD_ARM 0x01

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
} qp_command;

typedef struct {
  uint8_t protocol;
  uint8_t fw_major;
  uint8_t fw_minor;
  uint8_t reset_flags;
  uint16_t telemetry_hz;
} qp_hello;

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
/* Return 1 and fill *out when len matches the type's payload length, else 0. */
uint8_t qp_unpack_telemetry(const uint8_t *payload, uint8_t len, qp_telemetry *out);
uint8_t qp_unpack_command(const uint8_t *payload, uint8_t len, qp_command *out);
uint8_t qp_unpack_hello(const uint8_t *payload, uint8_t len, qp_hello *out);

void qp_parser_init(qp_parser *p);
/* Append one received byte; then call qp_parser_next until it returns 0. */
void qp_parser_push(qp_parser *p, uint8_t byte);
/* Return 1 when a frame with a valid CRC is available in p->type/seq/len/payload. */
uint8_t qp_parser_next(qp_parser *p);

#ifdef __cplusplus
}
#endif

#endif
