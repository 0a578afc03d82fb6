#!/usr/bin/env python3
"""Write examples/logs/rtk-capture.nmea: a synthetic raw capture of an RTK receiver, as a
logger saves what the serial port gave, for `paddysim replay` (README, "Replay of receiver
captures"). Deterministic (seeded): running it again writes the same bytes.

A 60 m drive at 0.7 m/s along the AB line printed at the end, 10 Hz GGA at 10 decimals of
minutes with a proprietary tail (about 125 bytes each), a weave of 3 cm over 15 s and 1.5 cm
of white noise (an XTE RMS of about 2.6 cm), a float stretch, talkers GN/GP/GL/GA/GB, line
endings CRLF, lone CR and LF in turn, once a second GSA, RMC, VTG, PUBX and GSV, one
sentence with a bad checksum and one line of garbage; it runs across midnight UTC.
"""
import math
import random
import sys

random.seed(7)
A = (35.8901234, 128.6105678)
AZIMUTH = math.radians(75.0)
LENGTH_M, SPEED_MPS = 60.0, 0.7
R = 6378137.0


def moved(lat, lon, de, dn):
    return lat + math.degrees(dn / R), lon + math.degrees(de / (R * math.cos(math.radians(lat))))


def angle(x, width):
    d = int(abs(x))
    return f"{d:0{width}d}{(abs(x) - d) * 60:013.10f}"


def sentence(body):
    c = 0
    for ch in body.encode():
        c ^= ch
    return f"${body}*{c:02X}"


out = []
t0 = 23 * 3600 + 59 * 60 + 30.0
talkers = ["GN", "GP", "GL", "GA", "GB"]
endings = ["\r\n", "\r", "\n"]
for i in range(int(LENGTH_M / SPEED_MPS * 10)):
    t = i / 10
    e = 0.03 * math.sin(2 * math.pi * t / 15) + random.gauss(0, 0.015)
    s = SPEED_MPS * t
    lat, lon = moved(A[0], A[1], s * math.sin(AZIMUTH) + e * math.cos(AZIMUTH),
                     s * math.cos(AZIMUTH) - e * math.sin(AZIMUTH))
    sod = (t0 + t) % 86400
    hms = f"{int(sod // 3600):02d}{int(sod % 3600 // 60):02d}{sod % 60:05.2f}"
    quality = 5 if 300 <= i < 330 else 4
    out.append(sentence(f"{talkers[i % 5]}GGA,{hms},{angle(lat, 2)},N,{angle(lon, 3)},E,{quality},31,"
                        f"0.55,41.2345,M,26.1234,M,1.0,0123,H:0.011,V:0.019,BASE-7") + endings[i % 3])
    if i % 10 == 0:
        out.append(sentence("GNGSA,A,3,01,02,03,04,05,06,07,08,09,10,11,12,1.0,0.55,0.8") + "\r\n")
        out.append(sentence(f"GNRMC,{hms},A,{angle(lat, 2)},N,{angle(lon, 3)},E,1.361,75.0,311226,,,R") + "\r\n")
        out.append(sentence("GNVTG,75.0,T,,M,1.361,N,2.520,K,R") + "\r\n")
        out.append(sentence("PUBX,00,081350.00,4717.113210,N,00833.915187,E,546.589,G3,2.1,2.0,0.007,"
                            "77.52,0.007,,0.92,1.19,0.77,9,0,0") + "\n")
        out.append(sentence("GPGSV,3,1,12,01,40,083,46,02,17,308,41,12,07,344,39,14,22,228,45") + "\r\n")
    if i == 200:
        out.append("$GNGGA,235950.00,3553.4074,N,12836.6340,E,4,31,0.55,41.2,M,26.1,M,1.0,0123*00\r\n")
    if i == 400:
        out.append("\x00\x13garbage from a reconnect\r\n")
path = sys.argv[1] if len(sys.argv) > 1 else "examples/logs/rtk-capture.nmea"
with open(path, "w", newline="") as f:
    f.write("".join(out))
lat, lon = moved(A[0], A[1], LENGTH_M * math.sin(AZIMUTH), LENGTH_M * math.cos(AZIMUTH))
print(f"--ab-line {A[0]},{A[1]},{lat:.9f},{lon:.9f}")
