# Host builds of the firmware (the Python tests and benchmark build the same programs through
# mantagrid.platform.hardware.emulator, cached by a hash of the sources; this is for humans).
#
#   make -C firmware/host            # the emulator: build/firmware-host/mantagrid-emulator
#   make -C firmware/host test       # build and run the firmware unit tests
CXX ?= g++
CXXFLAGS ?= -std=c++17 -O2 -Wall -Wextra
FW := ..
OUT := ../../build/firmware-host
SRC := $(wildcard $(FW)/src/*.cpp)
HDR := $(wildcard $(FW)/src/*.h) $(wildcard *.h)
INC := -I$(FW)/src -I. -I$(FW)
SKETCH := $(FW)/mantagrid_actuator/mantagrid_actuator.ino

.PHONY: all emulator test clean
all: emulator
emulator: $(OUT)/mantagrid-emulator

$(OUT)/mantagrid-emulator: $(SRC) arduino_shim.cpp sim_motor.cpp emulator_main.cpp $(SKETCH) $(HDR)
	mkdir -p $(OUT)
	$(CXX) $(CXXFLAGS) $(INC) -o $@ $(SRC) arduino_shim.cpp sim_motor.cpp emulator_main.cpp -x c++ $(SKETCH) -x none

$(OUT)/mantagrid-firmware-tests: $(SRC) sim_motor.cpp test_firmware.cpp $(HDR)
	mkdir -p $(OUT)
	$(CXX) $(CXXFLAGS) $(INC) -o $@ $(SRC) sim_motor.cpp test_firmware.cpp

test: $(OUT)/mantagrid-firmware-tests
	$(OUT)/mantagrid-firmware-tests

clean:
	rm -rf $(OUT)
