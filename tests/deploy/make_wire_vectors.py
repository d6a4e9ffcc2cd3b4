#!/usr/bin/env python3
"""Reference byte vectors of unitree_hg LowCmd_ and LowState_, made independently of the C++ code.

The layouts are the struct formats of unitree_sdk2_python's C-layout packing
(robot-side.md 4.1): LowCmd '<2B2x' + 35 x 'B3x5fI' + '5I', LowState '<2I2B2xI' + '13fh2x' +
35 x 'B3x4f2hf7I' + '40B5I'. The CRC is Unitree's Crc32Core written bit by bit as the Python SDK
does (polynomial 0x04C11DB7, initial 0xFFFFFFFF, each 32-bit little-endian word MSB first), over
every word but the last. Writes wire_vectors.json beside this file (or to argv[1]).
"""
import json
import os
import struct
import sys

MOTOR_CMD = 'B3x5fI'
MOTOR_STATE = 'B3x4f2hf7I'
LOW_CMD = '<2B2x' + MOTOR_CMD * 35 + '5I'
LOW_STATE = '<2I2B2xI' + '13fh2x' + MOTOR_STATE * 35 + '40B5I'


def crc32_core(words):
    crc = 0xFFFFFFFF
    poly = 0x04C11DB7
    for data in words:
        bit = 1 << 31
        for _ in range(32):
            if crc & 0x80000000:
                crc = ((crc << 1) & 0xFFFFFFFF) ^ poly
            else:
                crc = (crc << 1) & 0xFFFFFFFF
            if data & bit:
                crc ^= poly
            bit >>= 1
    return crc


def with_crc(fmt, values):
    raw = struct.pack(fmt, *values[:-1], 0)
    words = struct.unpack('<%dI' % (len(raw) // 4), raw)
    crc = crc32_core(words[:-1])
    return struct.pack(fmt, *values[:-1], crc), crc


def low_cmd():
    # 29 enabled motors with distinct values, the 6 spare slots zero, mode_machine 5.
    v = [0, 5]
    for i in range(35):
        if i < 29:
            v += [1, 0.01 * i - 0.1, 0.002 * i, 0.5 - 0.03 * i, 40.0 + 2.0 * i, 1.0 + 0.05 * i, 0]
        else:
            v += [0, 0.0, 0.0, 0.0, 0.0, 0.0, 0]
    v += [0, 0, 0, 0, 0]  # reserve[4], crc
    return v


def low_state(quat):
    v = [0, 0, 0, 5, 123456]                  # version[2], mode_pr, mode_machine, tick
    v += list(quat) + [0.01, -0.02, 0.03]     # quaternion, gyroscope
    v += [0.1, -0.2, 9.81] + [0.0, 0.0, 0.0]  # accelerometer, rpy (identity quaternion: 0)
    v += [0]                                  # temperature
    for i in range(35):
        if i < 29:
            v += [1, 0.02 * i - 0.3, -0.01 * i, 0.0, 0.25 * i - 3.0, 30 + i, 30 + i, 0.0,
                  0, 0, (7 if i == 11 else 0), 0, 0, 0, 0]
        else:
            v += [0, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0, 0, 0, 0, 0, 0, 0, 0]
    v += [0] * 40 + [0, 0, 0, 0, 0]
    return v


def offsets():
    # Field offsets from the packing formats (prefix sizes).
    size = struct.calcsize
    return {
        'LowCmd_.motor_cmd': size('<2B2x'),
        'LowCmd_.reserve': size('<2B2x' + MOTOR_CMD * 35),
        'LowCmd_.crc': size('<2B2x' + MOTOR_CMD * 35 + '4I'),
        'MotorCmd_.q': size('<B3x'),
        'MotorCmd_.kp': size('<B3x3f'),
        'MotorCmd_.reserve': size('<B3x5f'),
        'LowState_.tick': size('<2I2B2x'),
        'LowState_.imu_state': size('<2I2B2xI'),
        'IMUState_.temperature': size('<13f'),
        'LowState_.motor_state': size('<2I2B2xI13fh2x'),
        'MotorState_.tau_est': size('<B3x3f'),
        'MotorState_.temperature': size('<B3x4f'),
        'MotorState_.motorstate': size('<B3x4f2hf2I'),
        'LowState_.wireless_remote': size('<2I2B2xI13fh2x' + MOTOR_STATE * 35),
        'LowState_.crc': size('<2I2B2xI13fh2x' + MOTOR_STATE * 35 + '40B4I'),
    }


def main():
    cmd, cmd_crc = with_crc(LOW_CMD, low_cmd())
    state, state_crc = with_crc(LOW_STATE, low_state((1.0, 0.0, 0.0, 0.0)))
    out = {
        'sizes': {'LowCmd_': struct.calcsize(LOW_CMD), 'LowState_': struct.calcsize(LOW_STATE),
                  'MotorCmd_': struct.calcsize('<' + MOTOR_CMD), 'MotorState_': struct.calcsize('<' + MOTOR_STATE),
                  'IMUState_': struct.calcsize('<13fh2x')},
        'offsets': offsets(),
        'low_cmd': {'crc': cmd_crc, 'hex': cmd.hex()},
        'low_state': {'crc': state_crc, 'hex': state.hex()},
        # Crc32Core of the words 0, 1, ..., 249 and of 250 words 0xFFFFFFFF.
        'crc_counting_250': crc32_core(range(250)),
        'crc_ones_250': crc32_core([0xFFFFFFFF] * 250),
    }
    path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), 'wire_vectors.json')
    with open(path + '.tmp', 'w') as f:
        json.dump(out, f, indent=1, sort_keys=True)
        f.write('\n')
    os.replace(path + '.tmp', path)


if __name__ == '__main__':
    main()
