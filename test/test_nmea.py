"""NMEA 0183 core of the vessel driver: real-world sentences, counters, frames, fuzzing."""

import math
import random

import pytest
from ship_vessel_driver.nmea import (body_velocity, Command, command_sentence, enu_yaw, Fix,
                                     Heading, KNOT, LocalFrame, parse, RateOfTurn, sentence,
                                     SentenceParser, Velocity, yaw_rate)

# Classic examples of the NMEA 0183 literature, with their published checksums.
GGA = '$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47'
RMC = '$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A'
VTG = '$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48'
HDT = sentence('HEHDT,274.07,T')
ROT = sentence('HEROT,-3.5,A')


def test_real_world_sentences():
    g = parse(GGA)
    assert isinstance(g, Fix) and g.valid and g.talker == 'GP'
    assert g.time_s == 12 * 3600 + 35 * 60 + 19
    assert g.lat_deg == pytest.approx(48 + 7.038 / 60) and g.lon_deg == pytest.approx(11 + 31 / 60)
    r = parse(RMC)
    assert r.valid and r.sog_mps == pytest.approx(22.4 * KNOT) and r.cog_deg == 84.4
    v = parse(VTG)
    assert isinstance(v, Velocity) and v.cog_deg == 54.7 and v.sog_mps == pytest.approx(
        5.5 * KNOT)
    assert parse(HDT) == Heading('HE', 274.07)
    assert parse(ROT) == RateOfTurn('HE', -3.5, True)
    assert parse('$GNGGA,001043.00,4404.14036,N,12118.85961,W,1,12,0.98,1113.0,M,-21.3,M,,'
                 '*47').lon_deg == pytest.approx(-(121 + 18.85961 / 60))


def test_refusals_are_counted_by_kind():
    p = SentenceParser()
    lines = [GGA, GGA[:-2] + '00', GGA[:-3], 'GPGGA,no dollar', sentence('GPGSV,3,1,11'),
             sentence('GPGGA,123500,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,'),
             sentence('GPGGA,123520,,,,,0,00,,,M,,M,,'), b'\xff\xfe', sentence('GPHDT,400,T'),
             sentence('GPRMC,123521,V,,,,,,,230394,,')]
    out = [p.feed(line) for line in lines]
    assert p.counts == {'accepted': 3, 'checksum': 1, 'malformed': 3, 'truncated': 1,
                        'unsupported': 1, 'out_of_order': 1, 'dropouts': 2}
    assert out[0].valid and not out[6].valid and not out[9].valid
    assert p.refused() == 7


def test_command_sentences_round_trip():
    c = Command(7, 12.34, -150.5, 3.25)
    line = command_sentence(c)
    assert line.startswith('$PSHPC,7,12.340000,-150.500000,3.250000*')
    assert parse(line) == c
    with pytest.raises(ValueError, match='non-finite'):
        command_sentence(Command(0, 0.0, float('nan'), 0.0))


def test_local_frame_and_conventions():
    f = LocalFrame(48.0, 11.0)
    x, y = f.to_local(48.0 + 1 / 60, 11.0)
    assert x == pytest.approx(0.0, abs=1e-9) and y == pytest.approx(1853.3, rel=1e-3)
    x, _ = f.to_local(48.0, 11.0 + 1 / 60)
    assert x == pytest.approx(1853.3 * math.cos(math.radians(48.0)), rel=3e-3)
    assert enu_yaw(0.0) == pytest.approx(math.pi / 2) and enu_yaw(90.0) == pytest.approx(0.0)
    assert body_velocity(2.0, 30.0, 30.0) == pytest.approx((2.0, 0.0))
    u, v = body_velocity(1.0, 90.0, 0.0)  # bow north, moving east: to starboard
    assert u == pytest.approx(0.0, abs=1e-12) and v == pytest.approx(-1.0)
    assert yaw_rate(60.0) == pytest.approx(-math.pi / 180)  # to starboard = clockwise


def _mutate(rng, line):
    ops = ('flip', 'drop', 'insert', 'truncate', 'comma', 'checksum', 'bytes', 'swap')
    op = rng.choice(ops)
    i = rng.randrange(len(line))
    if op == 'flip':
        return line[:i] + chr(rng.randrange(32, 127)) + line[i + 1:], op
    if op == 'drop':
        return line[:i] + line[i + 1:], op
    if op == 'insert':
        return line[:i] + chr(rng.randrange(0, 256)) + line[i:], op
    if op == 'truncate':
        return line[:i], op
    if op == 'comma':
        return line[:i] + ',' + line[i:], op
    if op == 'checksum':
        bad = format((int(line[-2:], 16) + rng.randrange(1, 256)) % 256, '02X')
        return line[:-2] + bad, op
    if op == 'swap':
        fields = line.split(',')
        rng.shuffle(fields)
        return ','.join(fields), op
    return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 90))), op


def test_fuzz_ten_thousand_sentences():
    rng = random.Random(20261213)
    valid = [GGA, RMC, VTG, HDT, ROT, command_sentence(Command(1, 2.0, 3.0, 4.0))]
    p = SentenceParser()
    n, bad_checksums = 12000, 0
    for k in range(n):
        if k % 4 == 0:
            line = ''.join(chr(rng.randrange(0, 128)) for _ in range(rng.randrange(0, 100)))
        else:
            line, op = _mutate(rng, rng.choice(valid))
            bad_checksums += op == 'checksum'
        p.feed(line)  # must never raise
    assert p.counts['accepted'] + p.refused() == n
    assert p.counts['checksum'] >= bad_checksums > 1000
    assert p.refused() > 0.9 * n
