# Build the stand firmware with Debian's arduino-mk (gcc-avr + avr-libc + arduino-core-avr).
#   make                      -> build-uno/quad_stand.hex and .elf
#   make upload               -> flash an Uno on MONITOR_PORT (default /dev/ttyACM0)
#   make OBJDIR=/tmp/x        -> build elsewhere (what the package test does)
# The last two flags are what Debian's core needs with gcc-avr 5.4 (DESIGN.md section 8).
ARDUINO_DIR   ?= /usr/share/arduino
ARDMK_DIR     ?= /usr/share/arduino
TARGET         = quad_stand
BOARD_TAG      = uno
ARDUINO_LIBS   = Wire
CXXFLAGS_STD   = -std=gnu++11
CXXFLAGS      += -DDECIMAL_DIG=__DECIMAL_DIG__
CFLAGS_STD     = -std=gnu99
MONITOR_PORT  ?= /dev/ttyACM0
MONITOR_BAUDRATE = 115200
OBJDIR        ?= build-$(BOARD_TAG)

include $(ARDMK_DIR)/Arduino.mk
