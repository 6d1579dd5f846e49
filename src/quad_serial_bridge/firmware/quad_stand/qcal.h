/* IMU calibration of the stand firmware: EEPROM record, mounting orientation, stillness.
 *
 * Plain C99 without Arduino headers, like qproto.c, so the host tests compile it with gcc and
 * check it against the Python mirror (quad_serial_bridge/calibration.py). Spec:
 * docs/serial_protocol.md, "IMU calibration".
 */
#ifndef QCAL_H
#define QCAL_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define QC_MAGIC 0x51            /* 'Q' */
#define QC_VERSION 1
#define QC_RECORD_LEN 16         /* magic, version, orientation, valid, bias[3], trim[2], crc */
#define QC_VALID_GYRO 0x01
#define QC_VALID_LEVEL 0x02
#define QC_ORIENTATIONS 8        /* yaw 0/90/180/270 deg, +4: upside down (180 deg about X) */

#define QC_OK 0
#define QC_EMPTY 1               /* erased EEPROM (magic 0xFF): no calibration stored */
#define QC_BAD_VERSION 2
#define QC_BAD_CRC 3

typedef struct {
  uint8_t orientation;
  uint8_t valid;                 /* QC_VALID_GYRO | QC_VALID_LEVEL */
  int16_t gyro_bias[3];          /* sensor axes [LSB] */
  int16_t trim[2];               /* level trim roll, pitch [1e-4 rad] */
} qc_record;

/* Stillness over a calibration window: per axis min/max and sums of accel x, y, z and gyro. */
typedef struct {
  int32_t sum[6];
  int16_t lo[6], hi[6];
  uint16_t n;
} qc_still;

void qc_pack(const qc_record *r, uint8_t out[QC_RECORD_LEN]);
/* Return QC_OK and fill *r, or QC_EMPTY / QC_BAD_VERSION / QC_BAD_CRC (then *r untouched). */
uint8_t qc_unpack(const uint8_t in[QC_RECORD_LEN], qc_record *r);

/* Rotate a sensor-axis vector v[3] into the stand's body axes (X forward, Y left, Z up). */
void qc_orient(uint8_t orientation, int16_t v[3]);

void qc_still_reset(qc_still *s);
/* Add one sample: accel[3], gyro[3] in sensor axes [LSB]. */
void qc_still_add(qc_still *s, const int16_t accel[3], const int16_t gyro[3]);
/* Return 1 when every gyro axis spread (max - min) is <= gyro_lsb and every accel axis
 * spread is <= accel_lsb. */
uint8_t qc_still_ok(const qc_still *s, int16_t gyro_lsb, int16_t accel_lsb);
/* Mean of axis k (0..2 accel, 3..5 gyro) [LSB], rounded to nearest. */
int16_t qc_still_mean(const qc_still *s, uint8_t k);

#ifdef __cplusplus
}
#endif

#endif
