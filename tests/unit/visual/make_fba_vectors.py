#!/usr/bin/env python3
"""Computes the bit strings that fba_bitstream_test.cpp asserts, straight from the spec notes
(../shared/spec/fba-bitstream.md §4-§9, data/arith_coder.txt), independently of the C++ code.

Run by hand: python3 tests/unit/visual/make_fba_vectors.py. It prints each vector as a string of
0/1 (spaces separate syntax elements); the test holds them as literals.
"""

TOP, Q1, Q2, Q3 = 65535, 16384, 32768, 49152


class Encoder:
    """§9.6: the H.263 Annex E encoder with the 22-zero stuffing rule."""

    def __init__(self):
        self.bits, self.low, self.high, self.opposite, self.zeros = [], 0, TOP, 0, 0

    def put(self, b):
        self.bits.append(b)
        if b == 1:
            self.zeros = 0
        else:
            self.zeros += 1
            if self.zeros == 22:
                self.bits.append(1)
                self.zeros = 0

    def emit(self, b):
        self.put(b)
        while self.opposite > 0:
            self.put(1 - b)
            self.opposite -= 1

    def encode(self, cum, s):
        rng = self.high - self.low + 1
        self.high = self.low + rng * cum[s] // cum[0] - 1
        self.low = self.low + rng * cum[s + 1] // cum[0]
        while True:
            if self.high < Q2:
                self.emit(0)
            elif self.low >= Q2:
                self.emit(1)
                self.low -= Q2
                self.high -= Q2
            elif self.low >= Q1 and self.high < Q3:
                self.opposite += 1
                self.low -= Q1
                self.high -= Q1
            else:
                break
            self.low, self.high = 2 * self.low, 2 * self.high + 1

    def flush(self):
        self.opposite += 1
        self.emit(0 if self.low < Q1 else 1)
        return "".join(map(str, self.bits))


def uniform(n):
    return [n - k for k in range(n + 1)]


def segment(symbols):
    e = Encoder()
    for n, s in symbols:
        e.encode(uniform(n), s)
    return e.flush()


def field(value, width):
    return format(value, "0{}b".format(width))


def main():
    print("uniform(3) symbols 2, 0:", segment([(3, 2), (3, 0)]))
    print("uniform(2) symbol 0:", segment([(2, 0)]))
    print("uniform(16384) symbols 16383, 16383:", segment([(16384, 16383), (16384, 16383)]))
    print("empty segment:", segment([]))
    # An intra plane with open_jaw (FAP 3, QP 4) = 400 and head_yaw (FAP 49, QP 170) = -510 at
    # fap_quant 1: q = 100 in [-1080, 1080] and q = -3 in [-1860, 1860].
    header = " ".join([
        "1", "01",                                 # is_intra, fba_object_mask
        "1", field(25, 8), field(0, 4), "0",      # is_frame_rate, frame_rate, seconds, frequency_offset
        "0",                                      # is_time_code
        "0",                                      # skip_frames
        field(1, 5),                              # fap_quant
        "1 00",                                   # group 1
        "1 01 " + "1" + "0" * 15,                 # group 2: FAP 3 only
        "1 00", "1 00", "1 00", "1 00",           # groups 3-6
        "1 01 010",                               # group 7: FAP 49 only
        "1 00", "1 00", "1 00",                   # groups 8-10
        "0", "0",                                 # fba_suggested_gender, fba_object_coding_type
        "0000",                                   # no new_minmax list
    ])
    print("intra plane header:", header)
    print("intra plane FAP segment:", segment([(2161, 100 + 1080), (3721, -3 + 1860)]))
    # The inter plane after it: open_jaw 408 (d = +2 in [-360, 360]), head_yaw -510 (d = 0 in
    # [-600, 600]); the inter models are still uniform.
    print("inter plane header:", "0 01 0")
    print("inter plane FAP segment:", segment([(721, 2 + 360), (1201, 0 + 600)]))
    # An intra plane with FAP 1 only at fap_quant 0: selects 3 and 7, blend 40 (alphabet 0..63).
    print("viseme segment:", segment([(15, 3), (15, 7), (64, 40)]))
    # The intra plane again with an i_max list: open_jaw v = 2 (alphabet -1080..120), head_yaw
    # v = 1 (-1860..60); markers before the 1st, 5th, 9th and 13th FAP of groups 2..10.
    print("i_max list:", " ".join([
        "1 00010 1 1 1",  # group 2: marker, FAP 3, markers before FAPs 7, 11, 15
        "1 1 1", "1 1", "1", "1 1",  # groups 3-6
        "1 00001",        # group 7: marker, FAP 49
        "1 1 1", "1", "1"]))  # groups 8-10
    print("intra plane FAP segment with i_max:", segment([(1201, 100 + 1080), (1921, -3 + 1860)]))


if __name__ == "__main__":
    main()
