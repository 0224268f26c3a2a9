#!/usr/bin/env python3
"""Writes the OCU's alarm sounds (16-bit mono PCM WAV, 22.05 kHz) beside this script.

Run once after changing a sound; the WAVs are committed and compiled into the OCU by sounds.qrc.
"""
import math
import os
import struct
import wave

RATE = 22050
AMPLITUDE = 0.5
FADE_S = 0.005  # against clicks at the edges of a tone


def tone(freq_hz, duration_s, fade=True):
    n = int(round(duration_s * RATE))
    samples = []
    for i in range(n):
        gain = 1.0
        if fade:
            edge = min(i, n - 1 - i) / (FADE_S * RATE)
            gain = min(1.0, edge)
        samples.append(AMPLITUDE * gain * math.sin(2 * math.pi * freq_hz * i / RATE))
    return samples


def silence(duration_s):
    return [0.0] * int(round(duration_s * RATE))


def write(name, samples):
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), name)
    with wave.open(path, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(RATE)
        w.writeframes(b"".join(struct.pack("<h", int(s * 32767)) for s in samples))


write("ttc_beep.wav", tone(1000, 0.09))
# Whole cycles and no fade, so that the loop is seamless: 1400 Hz * 0.5 s = 700 cycles.
write("ttc_tone.wav", tone(1400, 0.5, fade=False))
write("link_lost.wav", tone(880, 0.15) + tone(440, 0.25))
write("failsafe.wav", sum((tone(700, 0.08) + tone(950, 0.08) for _ in range(3)), []))
write("localization.wav", tone(600, 0.12) + silence(0.08) + tone(600, 0.12))
write("battery.wav", tone(350, 0.35))
write("notice.wav", tone(523, 0.1) + tone(784, 0.16))
