/* The stand's serial link protocol in C (see qproto.h and docs/serial_protocol.md). */
#include "qproto.h"

uint16_t qp_crc16_update(uint16_t crc, uint8_t byte)
{
  /* CRC-16/CCITT-FALSE, bitwise: no 512-byte table in the Uno's 2 KB of RAM. */
  uint8_t i;
  crc ^= (uint16_t)byte << 8;
  for (i = 0; i < 8; i++) {
    crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x1021) : (uint16_t)(crc << 1);
  }
  return crc;
}

uint16_t qp_crc16(const uint8_t *data, uint8_t n)
{
  uint16_t crc = 0xFFFF;
  uint8_t i;
  for (i = 0; i < n; i++) {
    crc = qp_crc16_update(crc, data[i]);
  }
  return crc;
}

static void put16(uint8_t *p, uint16_t v)
{
  p[0] = (uint8_t)(v & 0xFF);
  p[1] = (uint8_t)(v >> 8);
}

static uint16_t get16(const uint8_t *p)
{
  return (uint16_t)(p[0] | ((uint16_t)p[1] << 8));
}

uint8_t qp_encode(uint8_t type, uint8_t seq, const uint8_t *payload, uint8_t len, uint8_t *out)
{
  uint8_t i;
  uint16_t crc;
  if (len > QP_MAX_PAYLOAD) {
    return 0;
  }
  out[0] = QP_SYNC0;
  out[1] = QP_SYNC1;
  out[2] = len;
  out[3] = type;
  out[4] = seq;
  for (i = 0; i < len; i++) {
    out[QP_HEADER_LEN + i] = payload[i];
  }
  crc = qp_crc16(out + 2, (uint8_t)(len + 3));
  put16(out + QP_HEADER_LEN + len, crc);
  return (uint8_t)(QP_HEADER_LEN + len + 2);
}

void qp_pack_telemetry(const qp_telemetry *t, uint8_t *p)
{
  uint8_t i;
  put16(p, (uint16_t)(t->t_us & 0xFFFF));
  put16(p + 2, (uint16_t)(t->t_us >> 16));
  for (i = 0; i < 3; i++) {
    put16(p + 4 + 2 * i, (uint16_t)t->att[i]);
    put16(p + 10 + 2 * i, (uint16_t)t->rate[i]);
  }
  p[16] = t->flags;
  p[17] = t->cmd_seq;
  for (i = 0; i < 4; i++) {
    put16(p + 18 + 2 * i, t->esc_us[i]);
  }
}

void qp_pack_command(const qp_command *c, uint8_t *p)
{
  uint8_t i;
  for (i = 0; i < 4; i++) {
    put16(p + 2 * i, c->esc_us[i]);
  }
  p[8] = c->flags;
  p[9] = c->tel_seq;
}

void qp_pack_hello(const qp_hello *h, uint8_t *p)
{
  p[0] = h->protocol;
  p[1] = h->fw_major;
  p[2] = h->fw_minor;
  p[3] = h->reset_flags;
  put16(p + 4, h->telemetry_hz);
}

uint8_t qp_unpack_telemetry(const uint8_t *p, uint8_t len, qp_telemetry *t)
{
  uint8_t i;
  if (len != QP_TELEMETRY_LEN) {
    return 0;
  }
  t->t_us = (uint32_t)get16(p) | ((uint32_t)get16(p + 2) << 16);
  for (i = 0; i < 3; i++) {
    t->att[i] = (int16_t)get16(p + 4 + 2 * i);
    t->rate[i] = (int16_t)get16(p + 10 + 2 * i);
  }
  t->flags = p[16];
  t->cmd_seq = p[17];
  for (i = 0; i < 4; i++) {
    t->esc_us[i] = get16(p + 18 + 2 * i);
  }
  return 1;
}

uint8_t qp_unpack_command(const uint8_t *p, uint8_t len, qp_command *c)
{
  uint8_t i;
  if (len != QP_COMMAND_LEN) {
    return 0;
  }
  for (i = 0; i < 4; i++) {
    c->esc_us[i] = get16(p + 2 * i);
  }
  c->flags = p[8];
  c->tel_seq = p[9];
  return 1;
}

uint8_t qp_unpack_hello(const uint8_t *p, uint8_t len, qp_hello *h)
{
  if (len != QP_HELLO_LEN) {
    return 0;
  }
  h->protocol = p[0];
  h->fw_major = p[1];
  h->fw_minor = p[2];
  h->reset_flags = p[3];
  h->telemetry_hz = get16(p + 4);
  return 1;
}

void qp_pack_status(const qp_status *s, uint8_t *p)
{
  uint8_t i;
  p[0] = s->mode;
  p[1] = s->status;
  put16(p + 2, s->req_id);
  p[4] = s->req_code;
  p[5] = s->req_result;
  p[6] = s->orientation;
  put16(p + 7, s->ramp_ms);
  put16(p + 9, s->vbat_mv);
  put16(p + 11, s->vbat_min_mv);
  for (i = 0; i < 3; i++) {
    put16(p + 13 + 2 * i, (uint16_t)s->gyro_bias[i]);
  }
  put16(p + 19, (uint16_t)s->trim[0]);
  put16(p + 21, (uint16_t)s->trim[1]);
}

uint8_t qp_unpack_status(const uint8_t *p, uint8_t len, qp_status *s)
{
  uint8_t i;
  if (len != QP_STATUS_LEN) {
    return 0;
  }
  s->mode = p[0];
  s->status = p[1];
  s->req_id = get16(p + 2);
  s->req_code = p[4];
  s->req_result = p[5];
  s->orientation = p[6];
  s->ramp_ms = get16(p + 7);
  s->vbat_mv = get16(p + 9);
  s->vbat_min_mv = get16(p + 11);
  for (i = 0; i < 3; i++) {
    s->gyro_bias[i] = (int16_t)get16(p + 13 + 2 * i);
  }
  s->trim[0] = (int16_t)get16(p + 19);
  s->trim[1] = (int16_t)get16(p + 21);
  return 1;
}

void qp_pack_request(const qp_request *r, uint8_t *p)
{
  p[0] = r->code;
  p[1] = r->arg;
  put16(p + 2, r->value);
  put16(p + 4, r->req_id);
}

uint8_t qp_unpack_request(const uint8_t *p, uint8_t len, qp_request *r)
{
  if (len != QP_REQUEST_LEN) {
    return 0;
  }
  r->code = p[0];
  r->arg = p[1];
  r->value = get16(p + 2);
  r->req_id = get16(p + 4);
  return 1;
}

void qp_parser_init(qp_parser *p)
{
  p->n = 0;
  p->frames_ok = 0;
  p->crc_errors = 0;
  p->bad_length = 0;
}

static void drop(qp_parser *p, uint8_t k)
{
  uint8_t i;
  for (i = k; i < p->n; i++) {
    p->buf[i - k] = p->buf[i];
  }
  p->n = (uint8_t)(p->n - k);
}

void qp_parser_push(qp_parser *p, uint8_t byte)
{
  if (p->n >= sizeof(p->buf)) {
    drop(p, 1);   /* only if the caller skipped qp_parser_next */
  }
  p->buf[p->n++] = byte;
}

uint8_t qp_parser_next(qp_parser *p)
{
  for (;;) {
    uint8_t start = 0, len, end, i;
    uint16_t crc;
    /* Find a sync pair; a lone trailing 0xA5 may be the start of the next one. */
    while (start + 1 < p->n && !(p->buf[start] == QP_SYNC0 && p->buf[start + 1] == QP_SYNC1)) {
      start++;
    }
    if (start + 1 >= p->n) {
      drop(p, (p->n && p->buf[p->n - 1] == QP_SYNC0) ? (uint8_t)(p->n - 1) : p->n);
      return 0;
    }
    drop(p, start);
    if (p->n < QP_HEADER_LEN) {
      return 0;
    }
    len = p->buf[2];
    if (len > QP_MAX_PAYLOAD) {
      p->bad_length++;
      drop(p, 1);
      continue;
    }
    end = (uint8_t)(QP_HEADER_LEN + len + 2);
    if (p->n < end) {
      return 0;
    }
    crc = qp_crc16(p->buf + 2, (uint8_t)(len + 3));
    if (crc != get16(p->buf + end - 2)) {
      p->crc_errors++;
      drop(p, 1);
      continue;
    }
    p->type = p->buf[3];
    p->seq = p->buf[4];
    p->len = len;
    for (i = 0; i < len; i++) {
      p->payload[i] = p->buf[QP_HEADER_LEN + i];
    }
    p->frames_ok++;
    drop(p, end);
    return 1;
  }
}
