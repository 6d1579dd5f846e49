/* IMU calibration of the stand firmware (see qcal.h and docs/serial_protocol.md). */
#include "qcal.h"
#include "qproto.h"

static void put16(uint8_t *p, int16_t v)
{
  p[0] = (uint8_t)((uint16_t)v & 0xFF);
  p[1] = (uint8_t)((uint16_t)v >> 8);
}

static int16_t get16(const uint8_t *p)
{
  return (int16_t)(uint16_t)(p[0] | ((uint16_t)p[1] << 8));
}

void qc_pack(const qc_record *r, uint8_t out[QC_RECORD_LEN])
{
  uint8_t i;
  uint16_t crc;
  out[0] = QC_MAGIC;
  out[1] = QC_VERSION;
  out[2] = r->orientation;
  out[3] = r->valid;
  for (i = 0; i < 3; i++) {
    put16(out + 4 + 2 * i, r->gyro_bias[i]);
  }
  put16(out + 10, r->trim[0]);
  put16(out + 12, r->trim[1]);
  crc = qp_crc16(out, QC_RECORD_LEN - 2);
  out[14] = (uint8_t)(crc & 0xFF);
  out[15] = (uint8_t)(crc >> 8);
}

uint8_t qc_unpack(const uint8_t in[QC_RECORD_LEN], qc_record *r)
{
  uint8_t i;
  uint16_t crc;
  if (in[0] == 0xFF && in[1] == 0xFF) {
    return QC_EMPTY;
  }
  crc = qp_crc16(in, QC_RECORD_LEN - 2);
  if (in[14] != (uint8_t)(crc & 0xFF) || in[15] != (uint8_t)(crc >> 8) || in[0] != QC_MAGIC) {
    return QC_BAD_CRC;
  }
  if (in[1] != QC_VERSION || in[2] >= QC_ORIENTATIONS) {
    return QC_BAD_VERSION;
  }
  r->orientation = in[2];
  r->valid = in[3];
  for (i = 0; i < 3; i++) {
    r->gyro_bias[i] = get16(in + 4 + 2 * i);
  }
  r->trim[0] = get16(in + 10);
  r->trim[1] = get16(in + 12);
  return QC_OK;
}

static int16_t neg(int16_t v)
{
  return v == -32768 ? 32767 : (int16_t)-v;
}

void qc_orient(uint8_t orientation, int16_t v[3])
{
  int16_t x = v[0], y = v[1], t;
  if (orientation & 4) {          /* upside down: 180 deg about X */
    y = neg(y);
    v[2] = neg(v[2]);
  }
  switch (orientation & 3) {      /* sensor X turned by 90 deg steps about Z (to the left) */
  case 1:
    t = x;
    x = neg(y);
    y = t;
    break;
  case 2:
    x = neg(x);
    y = neg(y);
    break;
  case 3:
    t = x;
    x = y;
    y = neg(t);
    break;
  default:
    break;
  }
  v[0] = x;
  v[1] = y;
}

void qc_still_reset(qc_still *s)
{
  uint8_t k;
  for (k = 0; k < 6; k++) {
    s->sum[k] = 0;
    s->lo[k] = 32767;
    s->hi[k] = -32768;
  }
  s->n = 0;
}

void qc_still_add(qc_still *s, const int16_t accel[3], const int16_t gyro[3])
{
  uint8_t k;
  for (k = 0; k < 6; k++) {
    int16_t v = k < 3 ? accel[k] : gyro[k - 3];
    s->sum[k] += v;
    if (v < s->lo[k]) {
      s->lo[k] = v;
    }
    if (v > s->hi[k]) {
      s->hi[k] = v;
    }
  }
  s->n++;
}

uint8_t qc_still_ok(const qc_still *s, int16_t gyro_lsb, int16_t accel_lsb)
{
  uint8_t k;
  if (s->n == 0) {
    return 0;
  }
  for (k = 0; k < 6; k++) {
    if ((int32_t)s->hi[k] - s->lo[k] > (k < 3 ? accel_lsb : gyro_lsb)) {
      return 0;
    }
  }
  return 1;
}

int16_t qc_still_mean(const qc_still *s, uint8_t k)
{
  int32_t sum = s->sum[k], n = s->n ? s->n : 1;
  return (int16_t)(sum >= 0 ? (sum + n / 2) / n : -((-sum + n / 2) / n));
}
