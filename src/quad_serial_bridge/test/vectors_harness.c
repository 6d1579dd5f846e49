/* Host harness: check the firmware's C codec (firmware/quad_stand/qproto.c) against the
 * test vectors. test_codec_c.py compiles it with gcc and feeds it lines on stdin:
 *   C <hex|-> <crc>                         CRC-16 of the bytes
 *   F <type> <seq> <hex> <raw fields...>    encode(raw) == hex and parse(hex) == raw
 *   S <hex> <count> [<type> <seq>]...       the frames the parser finds in a byte stream
 * It prints one "ok" or "FAIL ..." line per vector and exits non-zero on any failure.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "qproto.h"

static int unhex(const char *s, uint8_t *out)
{
  int n = 0;
  if (strcmp(s, "-") == 0) {
    return 0;
  }
  while (s[0] && s[1]) {
    unsigned v;
    sscanf(s, "%2x", &v);
    out[n++] = (uint8_t)v;
    s += 2;
  }
  return n;
}

static uint8_t pack(int type, const long *raw, uint8_t *payload)
{
  int i;
  if (type == QP_TYPE_TELEMETRY) {
    qp_telemetry t;
    t.t_us = (uint32_t)raw[0];
    for (i = 0; i < 3; i++) {
      t.att[i] = (int16_t)raw[1 + i];
      t.rate[i] = (int16_t)raw[4 + i];
    }
    t.flags = (uint8_t)raw[7];
    t.cmd_seq = (uint8_t)raw[8];
    for (i = 0; i < 4; i++) {
      t.esc_us[i] = (uint16_t)raw[9 + i];
    }
    qp_pack_telemetry(&t, payload);
    return QP_TELEMETRY_LEN;
  }
  if (type == QP_TYPE_COMMAND) {
    qp_command c;
    for (i = 0; i < 4; i++) {
      c.esc_us[i] = (uint16_t)raw[i];
    }
    c.flags = (uint8_t)raw[4];
    c.tel_seq = (uint8_t)raw[5];
    qp_pack_command(&c, payload);
    return QP_COMMAND_LEN;
  }
  if (type == QP_TYPE_SIM_RESET) {
    return QP_SIM_RESET_LEN;
  }
  if (type == QP_TYPE_STATUS) {
    qp_status s;
    s.mode = (uint8_t)raw[0];
    s.status = (uint8_t)raw[1];
    s.req_id = (uint16_t)raw[2];
    s.req_code = (uint8_t)raw[3];
    s.req_result = (uint8_t)raw[4];
    s.orientation = (uint8_t)raw[5];
    s.ramp_ms = (uint16_t)raw[6];
    s.vbat_mv = (uint16_t)raw[7];
    s.vbat_min_mv = (uint16_t)raw[8];
    for (i = 0; i < 3; i++) {
      s.gyro_bias[i] = (int16_t)raw[9 + i];
    }
    s.trim[0] = (int16_t)raw[12];
    s.trim[1] = (int16_t)raw[13];
    qp_pack_status(&s, payload);
    return QP_STATUS_LEN;
  }
  if (type == QP_TYPE_REQUEST) {
    qp_request r = {(uint8_t)raw[0], (uint8_t)raw[1], (uint16_t)raw[2], (uint16_t)raw[3]};
    qp_pack_request(&r, payload);
    return QP_REQUEST_LEN;
  }
  {
    qp_hello h = {(uint8_t)raw[0], (uint8_t)raw[1], (uint8_t)raw[2], (uint8_t)raw[3],
                  (uint16_t)raw[4]};
    qp_pack_hello(&h, payload);
    return QP_HELLO_LEN;
  }
}

static int unpack_matches(int type, const qp_parser *p, const long *raw)
{
  int i;
  if (type == QP_TYPE_TELEMETRY) {
    qp_telemetry t;
    if (!qp_unpack_telemetry(p->payload, p->len, &t)) return 0;
    if ((long)t.t_us != raw[0] || t.flags != raw[7] || t.cmd_seq != raw[8]) return 0;
    for (i = 0; i < 3; i++) {
      if (t.att[i] != raw[1 + i] || t.rate[i] != raw[4 + i]) return 0;
    }
    for (i = 0; i < 4; i++) {
      if (t.esc_us[i] != raw[9 + i]) return 0;
    }
    return 1;
  }
  if (type == QP_TYPE_COMMAND) {
    qp_command c;
    if (!qp_unpack_command(p->payload, p->len, &c)) return 0;
    for (i = 0; i < 4; i++) {
      if (c.esc_us[i] != raw[i]) return 0;
    }
    return c.flags == raw[4] && c.tel_seq == raw[5];
  }
  if (type == QP_TYPE_SIM_RESET) {
    return p->len == QP_SIM_RESET_LEN;
  }
  if (type == QP_TYPE_STATUS) {
    qp_status s;
    if (!qp_unpack_status(p->payload, p->len, &s)) return 0;
    if (s.mode != raw[0] || s.status != raw[1] || s.req_id != raw[2] || s.req_code != raw[3] ||
        s.req_result != raw[4] || s.orientation != raw[5] || s.ramp_ms != raw[6] ||
        s.vbat_mv != raw[7] || s.vbat_min_mv != raw[8] || s.trim[0] != raw[12] ||
        s.trim[1] != raw[13]) return 0;
    for (i = 0; i < 3; i++) {
      if (s.gyro_bias[i] != raw[9 + i]) return 0;
    }
    return 1;
  }
  if (type == QP_TYPE_REQUEST) {
    qp_request r;
    if (!qp_unpack_request(p->payload, p->len, &r)) return 0;
    return r.code == raw[0] && r.arg == raw[1] && r.value == raw[2] && r.req_id == raw[3];
  }
  {
    qp_hello h;
    if (!qp_unpack_hello(p->payload, p->len, &h)) return 0;
    return h.protocol == raw[0] && h.fw_major == raw[1] && h.fw_minor == raw[2] &&
           h.reset_flags == raw[3] && h.telemetry_hz == raw[4];
  }
}

int main(void)
{
  char line[4096], hex[2048];
  uint8_t bytes[1024], frame[QP_MAX_FRAME], payload[QP_MAX_PAYLOAD];
  int failures = 0, index = 0;
  while (fgets(line, sizeof(line), stdin)) {
    char kind = line[0];
    index++;
    if (kind == 'C') {
      unsigned want;
      int n;
      sscanf(line + 2, "%2047s %x", hex, &want);
      n = unhex(hex, bytes);
      if (qp_crc16(bytes, (uint8_t)n) != want) {
        printf("FAIL %d crc %04X != %04X\n", index, qp_crc16(bytes, (uint8_t)n), want);
        failures++;
        continue;
      }
    } else if (kind == 'F') {
      int type, seq, n, m, i, pos = 0, used, found = 0;
      long raw[16];
      qp_parser p;
      sscanf(line + 2, "%d %d %2047s%n", &type, &seq, hex, &pos);
      for (i = 0; i < 16 && sscanf(line + 2 + pos, "%ld%n", &raw[i], &used) == 1; i++) {
        pos += used;
      }
      n = unhex(hex, bytes);
      m = qp_encode((uint8_t)type, (uint8_t)seq, payload, pack(type, raw, payload), frame);
      if (m != n || memcmp(frame, bytes, (size_t)n) != 0) {
        printf("FAIL %d encode differs\n", index);
        failures++;
        continue;
      }
      qp_parser_init(&p);
      for (i = 0; i < n; i++) {
        qp_parser_push(&p, bytes[i]);
        while (qp_parser_next(&p)) {
          found++;
          if (p.type != type || p.seq != seq || !unpack_matches(type, &p, raw)) {
            found = -100;
          }
        }
      }
      if (found != 1) {
        printf("FAIL %d decode differs\n", index);
        failures++;
        continue;
      }
    } else if (kind == 'S') {
      int count, n, i, pos = 0, used, got = 0, ok = 1, want[64];
      qp_parser p;
      sscanf(line + 2, "%2047s %d%n", hex, &count, &pos);
      for (i = 0; i < 2 * count && i < 64; i++) {
        sscanf(line + 2 + pos, "%d%n", &want[i], &used);
        pos += used;
      }
      n = unhex(hex, bytes);
      qp_parser_init(&p);
      for (i = 0; i < n; i++) {
        qp_parser_push(&p, bytes[i]);
        while (qp_parser_next(&p)) {
          if (got >= count || p.type != want[2 * got] || p.seq != want[2 * got + 1]) {
            ok = 0;
          }
          got++;
        }
      }
      if (!ok || got != count) {
        printf("FAIL %d stream: %d frames, want %d\n", index, got, count);
        failures++;
        continue;
      }
    } else {
      continue;
    }
    printf("ok %d\n", index);
  }
  return failures ? 1 : 0;
}
