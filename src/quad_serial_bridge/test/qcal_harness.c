/* Host harness: the firmware's calibration code (firmware/quad_stand/qcal.c) line by line, so
 * test_calibration.py can compare it with the Python mirror (quad_serial_bridge/calibration.py).
 *   P <orientation> <valid> <bx> <by> <bz> <trim_roll> <trim_pitch>  -> the record in hex
 *   U <hex>                                                     -> status and the fields
 *   O <orientation> <x> <y> <z>                                 -> the vector in body axes
 *   S <gyro_lsb> <accel_lsb> <n> <ax ay az gx gy gz>...         -> still_ok and the 6 means
 */
#include <stdio.h>
#include <string.h>
#include "qcal.h"

int main(void)
{
  char line[8192];
  while (fgets(line, sizeof line, stdin)) {
    int pos = 0, used, i, k;
    if (line[0] == 'P') {
      int o, valid, b[3], t[2];
      qc_record r;
      uint8_t out[QC_RECORD_LEN];
      sscanf(line + 2, "%d %d %d %d %d %d %d", &o, &valid, &b[0], &b[1], &b[2], &t[0], &t[1]);
      r.orientation = (uint8_t)o;
      r.valid = (uint8_t)valid;
      for (i = 0; i < 3; i++) {
        r.gyro_bias[i] = (int16_t)b[i];
      }
      r.trim[0] = (int16_t)t[0];
      r.trim[1] = (int16_t)t[1];
      qc_pack(&r, out);
      for (i = 0; i < QC_RECORD_LEN; i++) {
        printf("%02X", out[i]);
      }
      printf("\n");
    } else if (line[0] == 'U') {
      uint8_t in[QC_RECORD_LEN];
      qc_record r;
      uint8_t st;
      for (i = 0; i < QC_RECORD_LEN; i++) {
        unsigned v;
        sscanf(line + 2 + 2 * i, "%2x", &v);
        in[i] = (uint8_t)v;
      }
      memset(&r, 0, sizeof r);
      st = qc_unpack(in, &r);
      printf("%d %d %d %d %d %d %d %d\n", st, r.orientation, r.valid, r.gyro_bias[0],
             r.gyro_bias[1], r.gyro_bias[2], r.trim[0], r.trim[1]);
    } else if (line[0] == 'O') {
      int o, x, y, z;
      int16_t v[3];
      sscanf(line + 2, "%d %d %d %d", &o, &x, &y, &z);
      v[0] = (int16_t)x;
      v[1] = (int16_t)y;
      v[2] = (int16_t)z;
      qc_orient((uint8_t)o, v);
      printf("%d %d %d\n", v[0], v[1], v[2]);
    } else if (line[0] == 'S') {
      int g, a, n;
      qc_still s;
      qc_still_reset(&s);
      sscanf(line + 2, "%d %d %d%n", &g, &a, &n, &pos);
      for (k = 0; k < n; k++) {
        int x[6];
        int16_t acc[3], gyr[3];
        for (i = 0; i < 6; i++) {
          sscanf(line + 2 + pos, "%d%n", &x[i], &used);
          pos += used;
        }
        for (i = 0; i < 3; i++) {
          acc[i] = (int16_t)x[i];
          gyr[i] = (int16_t)x[3 + i];
        }
        qc_still_add(&s, acc, gyr);
      }
      printf("%d", qc_still_ok(&s, (int16_t)g, (int16_t)a));
      for (i = 0; i < 6; i++) {
        printf(" %d", qc_still_mean(&s, (uint8_t)i));
      }
      printf("\n");
    }
  }
  return 0;
}
