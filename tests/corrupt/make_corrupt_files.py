#!/usr/bin/env python3
"""Writes the corrupt-input regression files of tests/corrupt/files/, each named by its defect.

Run by hand (python3, stdlib only): python3 tests/corrupt/make_corrupt_files.py
Every file is built from scratch here: a minimal valid MP4 (or OD access unit, DSI, SL packet, PNG, JPEG,
.fap text file) is assembled box by box (or line by line) and then broken in one place. Nothing
comes from an external corpus.
For each file the script prints where the defect sits; corrupt_inputs_test.cpp asserts those
offsets, so rerun the script and update the test together.
"""

import os
import struct
import sys
import zlib

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "files")
# The arithmetic coder of the FBA bit-exact vectors, written from the spec notes.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "unit", "visual"))
import make_fba_vectors as fba_vectors  # noqa: E402


def u8(v):
    return struct.pack(">B", v)


def u16(v):
    return struct.pack(">H", v)


def u32(v):
    return struct.pack(">I", v)


def u64(v):
    return struct.pack(">Q", v)


# ---------------------------------------------------------------------------------------------
# Boxes (ISO/IEC 14496-12 §4.2). A Box is serialized at a known file offset so that the script
# can report the offset of any field after corrupting it.


class Box:
    def __init__(self, kind, body=b"", kids=None, version=None, flags=0):
        self.kind = kind.encode() if isinstance(kind, str) else kind
        self.body = body          # fields after the (full) header, before the children
        self.kids = kids or []
        self.version = version    # not None: a FullBox
        self.flags = flags
        self.size_field = None    # overrides the 32-bit size written
        self.largesize = None     # writes size 1 and this 64-bit size
        self.offset = None        # set by serialize()
        self.size = None

    def child(self, kind, nth=0):
        found = [k for k in self.kids if k.kind == kind.encode()]
        return found[nth]

    def header_size(self):
        return 16 if self.largesize is not None else 8

    def payload_offset(self):
        return self.offset + self.header_size()

    def fields_offset(self):
        """Offset of the first field after the FullBox version/flags."""
        return self.payload_offset() + (4 if self.version is not None else 0)

    def serialize(self, at):
        self.offset = at
        content = b""
        if self.version is not None:
            content += u8(self.version) + self.flags.to_bytes(3, "big")
        content += self.body
        pos = at + self.header_size() + len(content)
        for kid in self.kids:
            data = kid.serialize(pos)
            content += data
            pos += len(data)
        self.size = self.header_size() + len(content)
        if self.largesize is not None:
            return u32(1) + self.kind + u64(self.largesize) + content
        size = self.size if self.size_field is None else self.size_field
        return u32(size) + self.kind + content


def full(kind, body=b"", kids=None, version=0, flags=0):
    return Box(kind, body, kids, version=version, flags=flags)


# ---------------------------------------------------------------------------------------------
# Descriptors (ISO/IEC 14496-1 §8.3.3 framing; systems.md §1-§2).


def size_bytes(n, width=None):
    """Expandable size: shortest form, or `width` bytes (the padded 80 80 .. nn form)."""
    groups = []
    while True:
        groups.insert(0, n & 0x7F)
        n >>= 7
        if n == 0:
            break
    if width is not None:
        groups = [0] * (width - len(groups)) + groups
    return bytes([(g | 0x80) if i + 1 < len(groups) else g for i, g in enumerate(groups)])


def desc(tag, payload, size=None):
    return u8(tag) + size_bytes(len(payload) if size is None else size) + payload


def decoder_config(stream_type, oti, dsi=None):
    body = u8(oti) + u8((stream_type << 2) | 1) + (1024).to_bytes(3, "big") + u32(0) + u32(0)
    if dsi is not None:
        body += desc(0x05, dsi)
    return desc(0x04, body)


SL_MP4 = desc(0x06, b"\x02")  # predefined 2, as MP4 files carry it


def es_descriptor(es_id=0, stream_type=3, oti=1, dsi=b"\x08\x20", size=None):
    body = u16(es_id) + u8(0) + decoder_config(stream_type, oti, dsi) + SL_MP4
    return desc(0x03, body, size)


# A BIFSConfig (v1): nodeIDbits 1, routeIDbits 0, isCommandStream 1, pixelMetric 1, no size.
BIFS_CONFIG = b"\x08\x30"


# ---------------------------------------------------------------------------------------------
# A minimal valid movie: ftyp, mdat (the samples), moov (mvhd, iods, one trak per track).


class Track:
    def __init__(self, track_id, samples, chunks=None, handler="sdsm", esd=None):
        self.track_id = track_id
        self.samples = samples             # list of bytes
        self.chunks = chunks or [len(samples)]  # samples per chunk
        self.handler = handler
        self.esd = esd if esd is not None else es_descriptor(dsi=BIFS_CONFIG)
        self.edits = None                  # elst body (after version/flags), or None
        self.elst_version = 0
        self.references = []               # tref entries: (type, [track IDs])


def build_trak(track, chunk_offsets, timescale=1000):
    tkhd = full("tkhd", u32(0) + u32(0) + u32(track.track_id) + u32(0) + u32(1000 * len(track.samples)) +
                b"\0" * 8 + u16(0) + u16(0) + u16(0) + u16(0) +
                b"".join(u32(v) for v in (0x10000, 0, 0, 0, 0x10000, 0, 0, 0, 0x40000000)) + u32(0) + u32(0),
                flags=1)
    mdhd = full("mdhd", u32(0) + u32(0) + u32(timescale) + u32(1000 * len(track.samples)) +
                u16(0x55C4) + u16(0))  # language 'und'
    hdlr = full("hdlr", u32(0) + track.handler.encode() + b"\0" * 12 + b"corrupt test\0")
    dinf = Box("dinf", kids=[full("dref", u32(1), [full("url ", flags=1)])])
    entry = Box("mp4s", b"\0" * 6 + u16(1), [full("esds", track.esd)])
    stsd = full("stsd", u32(1), [entry])
    stts = full("stts", u32(1) + u32(len(track.samples)) + u32(1000))
    runs = []
    for i, count in enumerate(track.chunks):
        if not runs or runs[-1][1] != count:
            runs.append((i + 1, count))
    stsc = full("stsc", u32(len(runs)) + b"".join(u32(first) + u32(count) + u32(1) for first, count in runs))
    stsz = full("stsz", u32(0) + u32(len(track.samples)) + b"".join(u32(len(s)) for s in track.samples))
    stco = full("stco", u32(len(chunk_offsets)) + b"".join(u32(o) for o in chunk_offsets))
    stbl = Box("stbl", kids=[stsd, stts, stsc, stsz, stco])
    minf = Box("minf", kids=[full("nmhd"), dinf, stbl])
    mdia = Box("mdia", kids=[mdhd, hdlr, minf])
    kids = [tkhd]
    if track.references:
        kids.append(Box("tref", kids=[Box(kind, b"".join(u32(i) for i in ids)) for kind, ids in track.references]))
    if track.edits is not None:
        kids.append(Box("edts", kids=[full("elst", track.edits, version=track.elst_version)]))
    kids.append(mdia)
    return Box("trak", kids=kids)


class Movie:
    def __init__(self, tracks):
        self.tracks = tracks
        self.ftyp = Box("ftyp", b"isom" + u32(0) + b"isom" + b"mp41")
        self.iods = full("iods", desc(0x10, u16((1 << 6) | 0x0F) + b"\xFF\xFE\xFF\xFF\xFE" +
                                      b"".join(desc(0x0E, u32(t.track_id)) for t in tracks)))
        self.mvhd = full("mvhd", u32(0) + u32(0) + u32(1000) + u32(1000) + u32(0x10000) + u16(0x100) +
                         b"\0" * 10 + b"".join(u32(v) for v in (0x10000, 0, 0, 0, 0x10000, 0, 0, 0, 0x40000000)) +
                         b"\0" * 24 + u32(len(tracks) + 1))
        self.moov_extra = []   # boxes appended to moov
        self.after = []        # top-level boxes after moov
        self.with_moov = True
        # mdat first, so that chunk offsets are known before moov is laid out.
        self.ftyp.serialize(0)
        data = b""
        self.chunk_offsets = []
        base = self.ftyp.size + 8
        for track in tracks:
            offsets, i = [], 0
            for count in track.chunks:
                offsets.append(base + len(data))
                for s in track.samples[i:i + count]:
                    data += s
                i += count
            self.chunk_offsets.append(offsets)
        self.mdat = Box("mdat", data)
        self.traks = [build_trak(t, o) for t, o in zip(tracks, self.chunk_offsets)]
        self.moov = Box("moov", kids=[self.mvhd, self.iods] + self.traks)

    def build(self):
        self.moov.kids += self.moov_extra
        self.moov_extra = []
        out = self.ftyp.serialize(0)
        out += self.mdat.serialize(len(out))
        if self.with_moov:
            out += self.moov.serialize(len(out))
        for box in self.after:
            out += box.serialize(len(out))
        return bytearray(out)


def stbl_box(movie, kind, track=0):
    trak = movie.traks[track]
    return trak.child("mdia").child("minf").child("stbl").child(kind)


def one_track(samples=None, chunks=None):
    samples = samples or [b"\xC0\x01\x02", b"\xC0\x03\x04\x05"]
    return Movie([Track(1, samples, chunks)])


# ---------------------------------------------------------------------------------------------

REPORT = []


def write(name, data, note, max_size=2048):
    assert len(data) < max_size, name
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(bytes(data))
    REPORT.append(f"{name:48s} {len(data):5d} bytes  {note}")


def mp4_files():
    # A top-level box claims more bytes than the file has.
    m = one_track()
    m.mdat.size_field = 0x00100000
    data = m.build()
    write("mp4-box-size-past-eof.mp4", data, f"mdat at byte {m.mdat.offset} claims 1048576 bytes")

    # A box whose size is smaller than its own 8-byte header.
    m = one_track()
    nmhd = m.traks[0].child("mdia").child("minf").child("nmhd")
    nmhd.size_field = 4
    data = m.build()
    write("mp4-box-size-smaller-than-header.mp4", data, f"moov/trak/mdia/minf/nmhd at byte {nmhd.offset} has size 4")

    # 64-bit largesize near 2^64 at top level: offset + size would wrap.
    m = one_track()
    free = Box("free", b"\0" * 8)
    free.largesize = 0xFFFFFFFFFFFFFFF8
    m.after.append(free)
    data = m.build()
    write("mp4-largesize-overflow.mp4", data, f"free at byte {free.offset}: largesize 2^64-8")

    # The same inside moov, where the parent bound must catch it.
    m = one_track()
    udta = Box("udta", b"\0" * 8)
    udta.largesize = 0xFFFFFFFFFFFFFFF8
    m.moov_extra.append(udta)
    data = m.build()
    write("mp4-largesize-overflow-in-moov.mp4", data, f"moov/udta at byte {udta.offset}: largesize 2^64-8")

    # Size 0 ("to the end of the file") is for top-level boxes only.
    m = one_track()
    udta = Box("udta", b"\0" * 8)
    udta.size_field = 0
    m.moov_extra.append(udta)
    data = m.build()
    write("mp4-size-zero-inside-moov.mp4", data, f"moov/udta at byte {udta.offset} has size 0")

    # The file ends in the middle of moov.
    m = one_track()
    data = m.build()
    cut = m.moov.offset + m.moov.size // 2
    write("mp4-truncated-in-moov.mp4", data[:cut],
          f"moov at byte {m.moov.offset} of {m.moov.size} bytes, file cut at {cut}")

    # stsz entry count whose table would be 16 GiB.
    m = one_track()
    stsz = stbl_box(m, "stsz")
    stsz.body = u32(0) + u32(0xFFFFFFFF) + stsz.body[8:]
    data = m.build()
    write("mp4-stsz-count-overflow.mp4", data, f"stsz entry count at byte {stsz.fields_offset() + 4}")

    # Constant-size stsz whose sample count is over Limits::max_samples_per_track.
    m = one_track()
    stsz = stbl_box(m, "stsz")
    stsz.body = u32(3) + u32(0xFFFFFFFF)
    data = m.build()
    write("mp4-stsz-constant-count-over-limit.mp4", data, f"stsz sample_count at byte {stsz.fields_offset() + 4}")

    # stsc first_chunk 0 (chunks are numbered from 1).
    m = one_track()
    stsc = stbl_box(m, "stsc")
    stsc.body = u32(1) + u32(0) + u32(2) + u32(1)
    data = m.build()
    write("mp4-stsc-first-chunk-zero.mp4", data, f"stsc entry 0 at byte {stsc.fields_offset() + 4}")

    # stsc samples_per_chunk 0, in the second entry.
    m = one_track(chunks=[1, 1])
    stsc = stbl_box(m, "stsc")
    stsc.body = u32(2) + u32(1) + u32(1) + u32(1) + u32(2) + u32(0) + u32(1)
    data = m.build()
    write("mp4-stsc-zero-samples-per-chunk.mp4", data, f"stsc entry 1 at byte {stsc.fields_offset() + 16}")

    # stsc maps samples to chunks that stco does not list: entries {1: 1 sample}, {3: 1 sample}
    # put samples 2 and 3 in chunks 2 and 3, but stco has only chunk 1 (which holds all 3).
    m = one_track(samples=[b"\xC0\x01", b"\xC0\x02", b"\xC0\x03"], chunks=[3])
    stsc = stbl_box(m, "stsc")
    stsc.body = u32(2) + u32(1) + u32(1) + u32(1) + u32(3) + u32(1) + u32(1)
    data = m.build()
    write("mp4-stsc-chunk-past-stco.mp4", data, f"stsc entry 1 at byte {stsc.fields_offset() + 16} names chunk 3")

    # The second chunk's offset is past the end of the file: opening succeeds, reading fails.
    m = one_track(chunks=[1, 1])
    stco = stbl_box(m, "stco")
    stco.body = u32(2) + u32(m.chunk_offsets[0][0]) + u32(0x10000)
    data = m.build()
    write("mp4-stco-offset-past-eof.mp4", data, f"stco entry 1 at byte {stco.fields_offset() + 8} = 65536")

    # udta nested 40 deep inside moov/udta. The reader does not descend into udta children,
    # so the 32-level box limit is not reached with default limits.
    m = one_track()
    inner = Box("udta", b"\0" * 4)
    for _ in range(39):
        inner = Box("udta", kids=[inner])
    m.moov.kids.insert(1, inner)  # after mvhd, before iods and trak
    data = m.build()
    entry = stbl_box(m, "stsd").child("mp4s")
    write("mp4-nesting-too-deep.mp4", data,
          f"moov/udta at byte {inner.offset}, payload {inner.payload_offset()}; mp4s payload {entry.payload_offset()}")

    # No moov at all.
    m = one_track()
    m.with_moov = False
    m.after.append(Box("free", b"\0" * 8))
    data = m.build()
    write("mp4-no-moov.mp4", data, f"file of {len(data)} bytes")

    # A second moov.
    m = one_track()
    data = m.build()
    second = m.moov.offset + m.moov.size
    data += data[m.moov.offset:second]
    write("mp4-two-moov.mp4", data, f"second moov at byte {second}")

    # tkhd track_ID 0.
    m = one_track()
    m.tracks[0].track_id = 0
    tkhd = m.traks[0].child("tkhd")
    tkhd.body = tkhd.body[:8] + u32(0) + tkhd.body[12:]
    data = m.build()
    write("mp4-track-id-zero.mp4", data, f"tkhd payload at {tkhd.payload_offset()}, track_ID at {tkhd.fields_offset() + 8}")

    # Two tracks with track_ID 1.
    m = Movie([Track(1, [b"\xC0\x01"]), Track(1, [b"\xC0\x02"])])
    data = m.build()
    write("mp4-duplicate-track-id.mp4", data, f"second trak at byte {m.traks[1].offset}")

    # minf without stbl.
    m = one_track()
    minf = m.traks[0].child("mdia").child("minf")
    minf.kids = [k for k in minf.kids if k.kind != b"stbl"]
    data = m.build()
    write("mp4-missing-stbl.mp4", data, f"trak at byte {m.traks[0].offset}")

    # stts covers 1 sample, stsz has 2.
    m = one_track()
    stts = stbl_box(m, "stts")
    stts.body = u32(1) + u32(1) + u32(1000)
    data = m.build()
    write("mp4-stts-count-mismatch.mp4", data, f"trak at byte {m.traks[0].offset}, stts at {stts.offset}")

    # A media edit with media_time -2^63: presentation_shift = 0 - media_time overflows int64.
    m = one_track()
    m.tracks[0].edits = u32(1) + u64(1000) + u64(0x8000000000000000) + u16(1) + u16(0)
    m.tracks[0].elst_version = 1
    m.traks[0] = build_trak(m.tracks[0], m.chunk_offsets[0])
    m.moov.kids[2] = m.traks[0]
    data = m.build()
    elst = m.traks[0].child("edts").child("elst")
    write("mp4-elst-media-time-overflow.mp4", data, f"elst media_time at byte {elst.fields_offset() + 12}")

    # ftyp shorter than major_brand + minor_version.
    m = one_track()
    m.ftyp.body = b"isom"
    data = m.build()
    write("mp4-ftyp-too-short.mp4", data, "ftyp payload at byte 8 has 4 bytes")

    # iods: an MP4_IOD of 3 bytes, too short for its profile-level indications.
    m = one_track()
    m.iods.body = desc(0x10, u16((1 << 6) | 0x0F) + b"\xFF")
    data = m.build()
    iod_payload = m.iods.fields_offset() + 2
    write("iods-truncated.mp4", data, f"MP4_IOD payload at byte {iod_payload}, ends at {iod_payload + 3}")

    # esds: the ES_Descriptor's size runs 10 bytes past the esds box.
    esd = es_descriptor(dsi=BIFS_CONFIG)
    m = Movie([Track(1, [b"\xC0\x01"], esd=es_descriptor(dsi=BIFS_CONFIG, size=len(esd) - 2 + 10))])
    data = m.build()
    esds = m.traks[0].child("mdia").child("minf").child("stbl").child("stsd").child("mp4s").child("esds")
    write("esds-descriptor-past-box.mp4", data,
          f"ES_Descriptor payload at byte {esds.fields_offset() + 2}, size {len(esd) - 2 + 10}, box has {len(esd) - 2}")

    # A BIFS track whose BIFSConfig (in the esds) is one byte: too short for either layout.
    m = Movie([Track(1, [b"\xC0\x01"], esd=es_descriptor(dsi=b"\x08"))])
    data = m.build()
    esds = m.traks[0].child("mdia").child("minf").child("stbl").child("stsd").child("mp4s").child("esds")
    # esds fields: 03 len | ES_ID(2) flags(1) | 04 len | 13 bytes | 05 01 | DSI
    dsi_at = esds.fields_offset() + 2 + 3 + 2 + 13 + 2
    write("mp4-bifsconfig-truncated-in-esds.mp4", data, f"DSI (1 byte) at byte {dsi_at}")

    # An InputSensor (Interaction, streamType 0x0A) track whose UIConfig names a deviceName of 9
    # bytes and holds 3 of them.
    m = Movie([Track(1, [b"\xC0\x01"]), Track(2, [b"\x00"], esd=es_descriptor(es_id=2, stream_type=0x0A, oti=0, dsi=b"\x09Key"))])
    data = m.build()
    esds = m.traks[1].child("mdia").child("minf").child("stbl").child("stsd").child("mp4s").child("esds")
    dsi_at = esds.fields_offset() + 2 + 3 + 2 + 13 + 2
    write("mp4-uiconfig-device-name-past-dsi.mp4", data, f"UIConfig (4 bytes) at byte {dsi_at}")


def od_track_files():
    # An OD track whose ObjectDescriptorUpdate names ES_ID_Ref 5; its mpod lists one track.
    od10 = u16((10 << 6) | 0x1F)
    au = desc(0x01, desc(0x11, od10 + desc(0x0F, u16(5))))
    scene = Track(1, [b"\xC0\x01"])
    objects = Track(2, [au], handler="odsm", esd=es_descriptor(stream_type=1, oti=1, dsi=None))
    objects.references = [("mpod", [1])]
    m = Movie([scene, objects])
    data = m.build()
    at = m.chunk_offsets[1][0]
    write("mp4-od-es-id-ref-outside-mpod.mp4", data,
          f"OD AU at byte {at} ({len(au)} bytes), its ES_ID_Ref at byte {at + 6}")


def od_files():
    od10 = u16((10 << 6) | 0x1F)  # ObjectDescriptorID 10, URL_Flag 0, reserved 11111

    # ES_ID_Ref inside an MP4_OD says 5 bytes; the MP4_OD has 2 left.
    mp4_od = desc(0x11, od10 + u8(0x0F) + u8(5) + u16(1))
    au = desc(0x01, mp4_od)
    write("od-descriptor-size-past-parent.od", au, "ES_ID_Ref size at byte 7, its payload at byte 8")

    # A descriptor size field of five bytes (80 80 80 80 00).
    au = desc(0x01, u8(0x11) + b"\x80\x80\x80\x80\x00")
    write("od-size-field-five-bytes.od", au, "MP4_OD tag at byte 2")

    # A valid ObjectDescriptorExecute, then a command with the forbidden tag 0x00.
    au = desc(0x08, u16(10 << 6)) + desc(0x00, u16(10 << 6))
    write("od-forbidden-tag-zero.od", au, "second command at byte 4")

    # The first command's size runs past the access unit.
    au = desc(0x01, mp4_od, size=127)
    write("od-command-size-past-au.od", au, f"command at byte 0 says 127, AU has {len(au) - 2} left")

    # ES_DescriptorUpdate whose ES_Descriptor (starting at bit 10) has no DecoderConfigDescriptor.
    es = desc(0x03, u16(5) + u8(0) + SL_MP4)
    bits = format(10, "010b") + "".join(format(b, "08b") for b in es)
    bits += "0" * (-len(bits) % 8)
    body = int(bits, 2).to_bytes(len(bits) // 8, "big")
    au = desc(0x03, body)
    write("od-es-descriptor-without-decoder-config.od", au, "ES_Descriptor payload at bit 42 (byte 5, bit 2)")

    # An ObjectDescriptorUpdate whose OD has a SegmentDescriptor (OCI) naming 9 bytes and holding 2.
    segment = desc(0x4B, struct.pack(">dd", 3.0, 3.0) + u8(9) + b"re")
    au = desc(0x01, desc(0x01, od10 + segment))
    name_at = len(au) - 3
    write("od-segment-name-past-descriptor.od", au, f"segmentNameLength at byte {name_at}")

    # A LanguageDescriptor (OCI) of 2 bytes in an OD; the syntax has 3.
    au = desc(0x01, desc(0x01, od10 + desc(0x43, b"en")))
    write("od-language-descriptor-of-two-bytes.od", au, f"LanguageDescriptor payload at byte {len(au) - 2}")

    # SLConfigDescriptor (custom) with timeStampLength 65.
    sl = (u8(0) + u8(0b11100100) + u32(1000) + u32(0) + u8(65) + u8(0) + u8(0) + u8(0) +
          ((0 << 12) | (0 << 7) | (0 << 2) | 3).to_bytes(2, "big"))
    es = desc(0x03, u16(3) + u8(0) + decoder_config(3, 1, BIFS_CONFIG) + desc(0x06, sl))
    od = desc(0x01, od10 + es)
    au = desc(0x01, od)
    sl_payload = len(au) - len(sl)
    write("od-sl-timestamp-length-over-64.od", au,
          f"SLConfig payload at byte {sl_payload}, timeStampLength at {sl_payload + 10}, fields end at {sl_payload + 16}")

    # ES_Descriptors nested 20 deep inside an ObjectDescriptor's ES_Descriptor. The parser reads
    # nested ES_Descriptors as opaque extensions, so Limits::max_descriptor_depth (16) is not
    # reached with default limits.
    inner = b""
    for _ in range(20):
        inner = desc(0x03, u16(7) + u8(0) + inner)
    es = desc(0x03, u16(3) + u8(0) + decoder_config(3, 1, BIFS_CONFIG) + SL_MP4 + inner)
    od = desc(0x01, od10 + es)
    au = desc(0x01, od)
    es_at = len(au) - len(es)
    write("od-nesting-too-deep.od", au, f"outer ES_Descriptor tag at byte {es_at}")


def dsi_and_sl_files():
    # BIFSConfig with hasSize set in both layouts but only 3 bytes: too short for either.
    write("bifsconfig-truncated.bin", b"\x00\x28\x50", "3 bytes; v1 needs 6, v2 needs 7")

    # A StringSensor UIConfig with its termChar and no delChar.
    write("uiconfig-string-sensor-without-del-char.bin", b"\x0cStringSensor\x0d", "termChar at byte 13, the last")

    # SL packet header under the config stated in corrupt_inputs_test.cpp (AU start/end, RAP,
    # 8-bit AU_seqNum, timestamps of 32 bits): DTS and CTS flags set, 3 bytes given.
    bits = "1" + "1" + "1" + format(0x2A, "08b") + "1" + "1" + "0" * 11
    write("sl-header-truncated.bin", int(bits, 2).to_bytes(3, "big"), "header needs 77 bits, 24 given")


# ---------------------------------------------------------------------------------------------
# BIFS access units in the fuzz target's framing (tests/fuzz/fuzz_bifs.cpp): two BIFSConfig bytes,
# then AUs separated by 0xA5. Hostile inputs of GPAC's decoder bug classes (gpac/gpac#3324 node
# recursion, #1970 PROTO lists, #2058 QP after its node) and of the ones found with them. Node
# codes and field ids are read from bifs/spec/nodes.txt, as the decoder's tables are generated.

NODES_TXT = os.path.join(os.path.dirname(OUT), "..", "..", "bifs", "spec", "nodes.txt")


def read_node_tables():
    nodes, ndts = {}, {}
    node = table = None
    with open(NODES_TXT) as f:
        for line in f:
            words = line.split()
            if not words or words[0].startswith("#"):
                continue
            if words[0] == "node":
                attrs = dict(w.split("=") for w in words[2:])
                node = nodes[words[1]] = {"version": int(attrs["version"]), "fields": {},
                                          "def_bits": int(attrs["DEF"].split("/")[1]),
                                          "in_bits": int(attrs["IN"].split("/")[1])}
                table = None
            elif words[0] == "ndt":
                attrs = dict(w.split("=") for w in words[2:])
                table = ndts[(words[1], int(attrs["version"]))] = {"bits": int(attrs["bits"]), "codes": {}}
                node = None
            elif table is not None:
                table["codes"][words[1]] = int(words[0])
            elif node is not None:
                cells = [c.strip() for c in line.split("|")]
                node["fields"][cells[4]] = {"def": cells[10], "in": cells[11]}
    return nodes, ndts


NODES, NDTS = read_node_tables()


class Bits:
    """MSB-first bit writer, as systems/core/bit_writer.hpp."""

    def __init__(self):
        self.bits = []

    def put(self, value, width):
        self.bits += [(value >> (width - 1 - i)) & 1 for i in range(width)]

    def float(self, value):
        self.put(struct.unpack(">I", struct.pack(">f", value))[0], 32)

    def node(self, ndt, name, def_id=None, id_bits=0):
        """A new node of a version-1 type: not USE, its code, DEF (ID - 1) or not."""
        table = NDTS[(ndt, 1)]
        self.put(0, 1)
        self.put(table["codes"][name], table["bits"])
        self.put(1 if def_id else 0, 1)
        if def_id:
            self.put(def_id - 1, id_bits)

    def instance(self, ndt, proto_id, id_bits):
        """A PROTO instance: escape out of version 1, PROTO code 1 of version 2, the ID, not DEF."""
        self.put(0, 1)
        self.put(0, NDTS[(ndt, 1)]["bits"])
        self.put(1, NDTS[(ndt, 2)]["bits"])
        self.put(proto_id, id_bits)
        self.put(0, 1)

    def field(self, node, field, in_proto_body=False):
        """A field in list mode: not the end, (in a PROTO body: not IS,) its DEF id."""
        self.put(0, 2 if in_proto_body else 1)
        self.put(int(NODES[node]["fields"][field]["def"]), NODES[node]["def_bits"])

    def in_field(self, node, field):
        self.put(int(NODES[node]["fields"][field]["in"]), NODES[node]["in_bits"])

    def mf_list(self):
        self.put(0b01, 2)  # not reserved, a list

    def vector_count(self, count):
        width = count.bit_length()
        self.put(width, 5)
        self.put(count, width)

    def top_group_children(self):
        """Group { children [ as the SFTopNode in list mode: the first item's "not the end" comes next."""
        self.node("SFTopNode", "Group")
        self.put(0, 1)
        self.field("Group", "children")
        self.mf_list()

    def scene_replace(self):
        self.put(3, 2)
        self.put(0, 7)  # reserved, no USENAMES; the PROTO list follows

    def position_qp(self, ndt, bits, def_id=None, id_bits=0):
        """QuantizationParameter { position3DQuant TRUE, [-1, 1]^3, NbBits bits }, no QP active."""
        self.node(ndt, "QuantizationParameter", def_id, id_bits)
        self.put(0, 1)
        self.field("QuantizationParameter", "position3DQuant")
        self.put(1, 1)
        for name, bound in (("position3DMin", -1.0), ("position3DMax", 1.0)):
            self.field("QuantizationParameter", name)
            for _ in range(3):
                self.float(bound)
        self.field("QuantizationParameter", "position3DNbBits")
        self.put(bits, 32)
        self.put(1, 1)

    def au(self):
        bits = self.bits + [0] * (-len(self.bits) % 8)
        data = bytes(int("".join(map(str, bits[i:i + 8])), 2) for i in range(0, len(bits), 8))
        self.bits = []
        return data


def bifs_config_bytes(version=1, node_id_bits=0, route_id_bits=0, proto_id_bits=0):
    return bytes([(0x80 if version == 2 else 0) | node_id_bits, (proto_id_bits << 5) | route_id_bits])


def fuzz_framed(config, units):
    """The framing, and the file bit offset where each AU starts."""
    data, starts = bytearray(config), []
    for i, unit in enumerate(units):
        assert 0xA5 not in unit, "an AU holds the separator byte"
        if i:
            data.append(0xA5)
        starts.append(8 * len(data))
        data += unit
    return bytes(data), starts


def bifs_files():
    # gpac/gpac#3324: Group { children [ Group { children [ ... ] } ] } 600 deep, list-coded. The
    # decoder stops at the 257th Group, before its USE bit.
    out = Bits()
    out.scene_replace()
    out.put(0, 1)
    out.node("SFTopNode", "Group")
    level_start = None
    for level in range(1, 600):
        out.put(0, 1)
        out.field("Group", "children")
        out.mf_list()
        out.put(0, 1)
        if level == 256:
            level_start = len(out.bits)
        out.node("SF3DNode", "Group")
    out.put(0b01, 2)
    for _ in range(1, 600):
        out.put(0b11, 2)
    out.put(0, 2)
    data, starts = fuzz_framed(bifs_config_bytes(), [out.au()])
    write("bifs-nodes-nested-past-the-depth-limit.fuzz", data,
          f"LimitExceeded at bit {starts[0] + level_start} (the 257th Group)")

    # The same through SFCommandBuffers: SceneReplace { Group { children [ Conditional { buffer
    # <the same> } ] } }, as deep as fits 2 KiB without a 0xA5 byte. Only traces and command dumps
    # decode the buffers.
    frame, framed = b"", None
    for level in range(280):
        out.scene_replace()
        out.put(0, 1)
        out.top_group_children()
        if level:
            out.put(0, 1)
            out.node("SF3DNode", "Conditional")
            out.put(0, 1)
            out.field("Conditional", "buffer")
            out.vector_count(len(frame))
            for byte in frame:
                out.put(byte, 8)
            out.put(1, 1)
        out.put(0b11, 2)
        out.put(0, 2)
        frame = out.au()
        if 0xA5 not in frame:
            framed = (level, frame)
    data, _ = fuzz_framed(bifs_config_bytes(), [framed[1]])
    write("bifs-command-buffers-nested-past-the-limit.fuzz", data, f"{framed[0]} buffers deep; traced 8 deep")

    # gpac/gpac#1970: a PROTO in the body of a PROTO in the body of ... 200 deep (protoID 1 bit).
    # The 65th moreProto is refused.
    out.scene_replace()
    for _ in range(200):
        out.put(0b1000, 4)  # moreProto, protoID 0, no field, not EXTERNPROTO
    out.put(0, 1)
    for _ in range(200):
        out.node("SFWorldNode", "Group")
        out.put(0b01, 2)
        out.put(0b00000, 5)  # no more body nodes, no ROUTEs, no quant/anim, end of the list
    out.node("SFTopNode", "Group")
    out.put(0b01, 2)
    out.put(0, 2)
    data, starts = fuzz_framed(bifs_config_bytes(version=2, proto_id_bits=1), [out.au()])
    write("bifs-protos-nested-past-the-limit.fuzz", data,
          f"LimitExceeded at bit {starts[0] + 9 + 64 * 4 + 1} (after the 65th moreProto)")

    # 4100 EXTERNPROTOs (no field, no URL) in one list: the 4097th moreProto is refused. The list
    # cannot be shorter than 4 KiB.
    for _ in range(4100):
        out.put(0b10, 2)       # moreProto, protoID 0
        out.put(0b0101100, 7)  # no field, EXTERNPROTO, url: not reserved, list, empty; no quant/anim
    out.bits = [1, 1] + [0] * 7 + out.bits + [0]
    out.node("SFTopNode", "Group")
    out.put(0b01, 2)
    out.put(0, 2)
    data, starts = fuzz_framed(bifs_config_bytes(version=2, proto_id_bits=1), [out.au()])
    write("bifs-proto-list-past-the-limit.fuzz", data,
          f"LimitExceeded at bit {starts[0] + 9 + 4096 * 9 + 1} (after the 4097th moreProto)", max_size=8192)

    # ProtoDelete of 4100 PROTO IDs of 0 bits: as a list (AU 1), refused after the 4097th
    # moreProto; as a vector of 5000 (AU 2, padded so the count fits the bits left), after the count.
    out.put(0b0001, 4)
    out.put(1, 8)
    out.put(1, 1)
    for _ in range(4100):
        out.put(1, 1)
    out.put(0b00, 2)
    listed = out.au()
    out.put(0b0001, 4)
    out.put(1, 8)
    out.put(0, 1)
    out.vector_count(5000)
    out.put(0, 5001)
    data, starts = fuzz_framed(bifs_config_bytes(version=2), [listed, out.au()])
    write("bifs-proto-delete-ids-past-the-limit.fuzz", data,
          f"LimitExceeded at bits {starts[0] + 13 + 4097} and {starts[1] + 13 + 5 + 13}")

    # PROTOs P0..P2, each body 250 Groups deep ending in an instance of the PROTO before it; the
    # scene an instance of P2. Instantiating P1 inside P2's body expands two bodies, 500 deep.
    out.scene_replace()
    for proto in range(3):
        out.put(1, 1)
        out.put(proto, 2)
        out.put(0b000, 3)  # no field, not EXTERNPROTO, no PROTO in the body
        out.node("SFWorldNode", "Group")
        for _ in range(1, 250):
            out.put(0, 1)
            out.field("Group", "children", in_proto_body=True)
            out.mf_list()
            out.put(0, 1)
            out.node("SF3DNode", "Group")
        out.put(0, 1)
        out.field("Group", "children", in_proto_body=True)
        out.mf_list()
        if proto:
            out.put(0, 1)
            before = len(out.bits)
            out.instance("SF3DNode", proto - 1, 2)
            if proto == 2:
                refused = before + 1 + 6 + 3 + 2  # after the instance's protoID
            out.put(0b01, 2)
        out.put(0b11, 2)
        for _ in range(1, 250):
            out.put(0b11, 2)
        out.put(0b0000, 4)
    out.put(0, 1)
    out.top_group_children()
    out.put(0, 1)
    out.instance("SF3DNode", 2, 2)
    out.put(0b01, 2)
    out.put(0b11, 2)
    out.put(0, 2)
    data, starts = fuzz_framed(bifs_config_bytes(version=2, proto_id_bits=2), [out.au()])
    write("bifs-proto-instances-nested-past-the-depth-limit.fuzz", data,
          f"LimitExceeded at bit {starts[0] + refused} (P1 instantiated in P2's body)")

    # 100,001 ROUTEs of one bit (not DEF; C.point to C.point, node IDs on 0 bits) in a vector:
    # the 100,001st is refused. The list cannot be shorter than 12 KiB.
    out.scene_replace()
    out.put(0, 1)
    out.top_group_children()
    out.put(0, 1)
    out.node("SF3DNode", "Shape")
    out.put(0, 1)
    out.field("Shape", "geometry")
    out.node("SFGeometryNode", "IndexedFaceSet")
    out.put(0, 1)
    out.field("IndexedFaceSet", "coord")
    out.node("SFCoordinateNode", "Coordinate", 1, 0)
    out.put(0b01, 2)
    out.put(0b1111, 4)
    out.put(0b10, 2)  # ROUTEs, a vector
    out.vector_count(100001)
    refused = len(out.bits) + 100000
    out.put(0, 100001 + 1)
    data, starts = fuzz_framed(bifs_config_bytes(), [out.au()])
    write("bifs-route-list-past-the-limit.fuzz", data,
          f"LimitExceeded at bit {starts[0] + refused} (the 100,001st ROUTE)", max_size=16384)

    # gpac/gpac#2058, a QP dropped with its failed list: AU 1, Group { children [ QP { 3 bits }
    # Transform { <DEF field 7> } ] } fails; AU 2, Group { children [ Group { children [ QP ] }
    # DEF T Transform { translation 1.5 2.5 3.5 } ] }; AU 3, FieldReplace of T.translation with
    # 4.5 5.5 6.5. Neither may be read under the dropped QP, nor the inner one.
    out.scene_replace()
    out.put(0, 1)
    out.top_group_children()
    out.put(0, 1)
    out.position_qp("SF3DNode", 3)
    out.put(0, 1)
    out.node("SF3DNode", "Transform")
    out.put(0b00, 2)
    out.put(7, NODES["Transform"]["def_bits"])
    refused = len(out.bits)
    out.put(0, 1)
    failed = out.au()
    out.scene_replace()
    out.put(0, 1)
    out.top_group_children()
    out.put(0, 1)
    out.node("SF3DNode", "Group")
    out.put(0, 1)
    out.field("Group", "children")
    out.mf_list()
    out.put(0, 1)
    out.position_qp("SF3DNode", 2)
    out.put(0b11, 2)
    out.put(0, 1)
    out.node("SF3DNode", "Transform", 1, 2)
    out.put(0, 1)
    out.field("Transform", "translation")
    for value in (1.5, 2.5, 3.5):
        out.float(value)
    out.put(0b111, 3)
    out.put(0b00, 2)
    scene = out.au()
    out.put(0b1001, 4)  # Replace, a field
    out.put(0, 2)       # node ID 1
    out.in_field("Transform", "translation")
    for value in (4.5, 5.5, 6.5):
        out.float(value)
    out.put(0, 1)
    data, starts = fuzz_framed(bifs_config_bytes(node_id_bits=2), [failed, scene, out.au()])
    write("bifs-quantizer-of-a-failed-list.fuzz", data,
          f"AU 1 Invalid at bit {starts[0] + refused}; AU 2 and 3 decode unquantised")

    # gpac/gpac#2058, a GlobalQuantizer whose node is gone: AU 1, Group { children [ DEF T
    # Transform {} ] }; AU 2, GlobalQuantizer DEF Q QP { 2 bits }, NodeDelete Q, FieldReplace of
    # T.translation with q = 0 3 1; AU 3, FieldReplace with q = 3 0 2.
    out.scene_replace()
    out.put(0, 1)
    out.top_group_children()
    out.put(0, 1)
    out.node("SF3DNode", "Transform", 1, 2)
    out.put(0b01, 2)
    out.put(0b11, 2)
    out.put(0b00, 2)
    scene = out.au()
    out.put(0b0001, 4)
    out.put(5, 8)  # GlobalQuantizer
    out.position_qp("SFWorldNode", 2, 2, 2)
    out.put(1, 1)
    out.put(0b0100, 4)  # Delete a node
    out.put(1, 2)       # node ID 2
    out.put(1, 1)
    for q, more in (((0, 3, 1), 0), ((3, 0, 2), 0)):
        out.put(0b1001, 4)
        out.put(0, 2)
        out.in_field("Transform", "translation")
        for component in q:
            out.put(component, 2)
        out.put(more, 1)
        if q == (0, 3, 1):
            installed = out.au()
    data, starts = fuzz_framed(bifs_config_bytes(node_id_bits=2), [scene, installed, out.au()])
    write("bifs-global-quantizer-outlives-its-node.fuzz", data, "decodes; T.translation -1 1 -1/3, then 1 -1 1/3")

    bifs_proto_bomb()


def proto_bomb_au(protos, copies, id_bits):
    """SceneReplace declaring P0 [] { Group {} } and P(k) [] { Group { children [ P(k-1) x copies ] } },
    the scene Group { children [ P(protos-1) ] }; returns the AU and, for each PROTO, the AU bit
    after the protoID of each instance in its body."""
    out = Bits()
    out.scene_replace()
    after_ids = []
    for proto in range(protos):
        out.put(1, 1)
        out.put(proto, id_bits)
        out.put(0b000, 3)  # no field, not EXTERNPROTO, no PROTO in the body
        out.node("SFWorldNode", "Group")
        after_ids.append([])
        out.put(0, 1)  # list mode
        if proto:
            out.field("Group", "children", in_proto_body=True)
            out.mf_list()
            for _ in range(copies):
                out.put(0, 1)
                out.instance("SF3DNode", proto - 1, id_bits)
                after_ids[-1].append(len(out.bits) - 1)  # before the instance's DEF bit
                out.put(0b01, 2)  # list mode, no field
            out.put(1, 1)
        out.put(1, 1)  # the end of the Group's fields
        out.put(0b0000, 4)  # no more body nodes, no ROUTEs, no quant/anim data
    out.put(0, 1)
    out.top_group_children()
    out.put(0, 1)
    out.instance("SF3DNode", protos - 1, id_bits)
    out.put(0b01, 2)
    out.put(0b11, 2)
    out.put(0, 2)
    return out.au(), after_ids


def bifs_proto_bomb():
    # A "billion laughs" of PROTOs: ten PROTOs, each body eight instances of the one before, so an
    # instance of P9 would be 8^9 bodies (306 M nodes) from 202 bytes of BIFS. As an MP4 with one
    # BIFS track (BIFSConfig v2, protoIDbits 4), so that `m4face scene` reads it. The expansion
    # budget (Limits::max_proto_instance_nodes, 100,000) holds P0..P5 (85,584 nodes in their
    # bodies); P6's first instance of P5 would add 74,898.
    out = Bits()
    out.put(0b00, 2)  # no 3D mesh coding, no predictive MF fields
    out.put(0, 5)     # nodeIDbits
    out.put(0, 5)     # routeIDbits
    out.put(4, 5)     # protoIDbits
    out.put(0b110, 3)  # command stream, pixel metric, no size
    config = out.au()
    au, after_ids = proto_bomb_au(10, 8, 4)
    movie = Movie([Track(1, [au], esd=es_descriptor(oti=2, dsi=config))])
    write("bifs-proto-expansion-bomb.mp4", movie.build(),
          f"a {len(au)}-byte AU; LimitExceeded at AU bit {after_ids[6][0]} (P6's first instance of P5)")


# ---------------------------------------------------------------------------------------------
# .fap text files (fap-semantics.md §11), each broken in one token. The note gives the line and
# column (1-based) of the token the reader must name.


def fap_mask(faps, entries=68):
    return " ".join("1" if n in faps else "0" for n in range(1, entries + 1))


def fap_file(name, lines, bad_line, bad_token, newline="\n"):
    """Writes lines; bad_token is located on line bad_line (1-based) for the report. Without a
    token, the position is the end of that line (or, past the last line, the end of the file)."""
    text = newline.join(lines) + newline
    if bad_line > len(lines):
        column = 1
    elif bad_token:
        column = lines[bad_line - 1].find(bad_token) + 1
    else:
        column = len(lines[bad_line - 1].rstrip()) + 1
    write(name, text.encode(), f"line {bad_line}, column {column}")


def fap_files():
    header = "2.1 corrupt 25 1"
    mask = fap_mask({3, 19, 48})
    # CRLF and a comment, so the line count is checked across both.
    fap_file("fap-nonnumeric-value.fap", ["# one frame", header, mask, "0 120 abc -3000"], 4, "abc", "\r\n")
    fap_file("fap-infinite-value.fap", [header, mask, "0 120 -4 -inf"], 3, "-inf")
    fap_file("fap-nan-value.fap", [header, mask, "0 nan -4 -3000"], 3, "nan")
    fap_file("fap-value-out-of-range.fap", [header, mask, "0 120 4294967296 -3000"], 3, "4294967296")
    fap_file("fap-viseme-select-out-of-range.fap", [header, fap_mask({1}), "0 3 15 32 0"], 3, "15")
    fap_file("fap-mask-entry-not-binary.fap", [header, mask.replace("1", "2", 1), "0 120 -4 -3000"], 2, "2")
    fap_file("fap-mask-too-short.fap", [header, fap_mask({3}, 60), "0 120"], 2, None)
    fap_file("fap-too-few-values.fap", [header, mask, "0 120 -4"], 3, None)
    fap_file("fap-too-many-values.fap", [header, mask, "0 120 -4 -3000 7"], 3, "7")
    fap_file("fap-truncated-after-mask.fap", [header, fap_mask({}), "0", mask], 5, None)
    fap_file("fap-bap-file.fap", ["0.0 bari21_1 25 1", fap_mask({}, 186), "0"], 1, "0.0")
    fap_file("fap-unknown-version.fap", ["3.0 future 25 1", mask, "0 120 -4 -3000"], 1, "3.0")
    fap_file("fap-bad-frame-rate.fap", ["2.1 corrupt -25 1", mask, "0 120 -4 -3000"], 1, "-25")
    fap_file("fap-negative-frame-number.fap", [header, mask, "-1 120 -4 -3000"], 3, "-1")


# ---------------------------------------------------------------------------------------------
# Raw FBA streams (fba-bitstream.md §2-§8): headers, then planes given as bit strings (the
# vectors of tests/unit/visual/make_fba_vectors.py), each broken in one field. The note gives the
# file bit offset of the field the decoder must name.

FBA_HEAD = bytes.fromhex("000001B062000001B523000001BA7F")  # VOS, VO of type FBA, fba_object, stuffing
FBA_INTRA_HEADER = ("1 01 1 00011001 0000 0 0 0 00001 1 00 1 01 1000000000000000 1 00 1 00 1 00 1 00 "
                    "1 01 010 1 00 1 00 1 00 0 0")
FBA_INTRA_SEGMENT = "0111010000100111000001011"


def fba_bits(planes):
    """Planes (bit strings) after their start codes, with next_start_code() stuffing, then the
    sequence end code; returns the bytes and the file bit offset of each plane's first bit."""
    bits = "".join(format(b, "08b") for b in FBA_HEAD)
    starts = []
    for n, plane in enumerate(planes):
        if n > 0:
            bits += "0" + "1" * (7 - len(bits) % 8) if len(bits) % 8 else "01111111"
        bits += format(0x000001BB, "032b")
        starts.append(len(bits))
        bits += plane.replace(" ", "")
    bits += "0" + "1" * (7 - len(bits) % 8) if len(bits) % 8 else "01111111"
    bits += format(0x000001B1, "032b")
    return int(bits, 2).to_bytes(len(bits) // 8, "big"), starts


def fba_files():
    intra = FBA_INTRA_HEADER + " 0000 " + FBA_INTRA_SEGMENT
    data, starts = fba_bits([intra])
    cut = starts[0] // 8 + 12  # inside the FAP segment, which starts 79 bits into the plane
    write("fba-truncated-intra-plane.fba", data[:cut], f"cut at byte {cut}, inside the plane starting at bit {starts[0]}")
    dct = FBA_INTRA_HEADER[:-1] + "1 0000 " + FBA_INTRA_SEGMENT
    data, starts = fba_bits([dct])
    write("fba-segment-mode.fba", data, f"fba_object_coding_type at bit {starts[0] + 74}")
    data, starts = fba_bits(["1 11" + intra[4:]])
    write("fba-bap-data.fba", data, f"fba_object_mask at bit {starts[0] + 1}")
    data, starts = fba_bits(["1 01 1 00000000 0000 0 0 0" + intra[26:]])
    write("fba-frame-rate-zero.fba", data, f"frame_rate at bit {starts[0] + 4}")
    # 40 zeros where the FAP segment starts: no stuffing 1 after the 22nd.
    data, starts = fba_bits([FBA_INTRA_HEADER + " 0000 " + "0" * 40])
    write("fba-missing-stuffing-bit.fba", data, f"stuffing due at bit {starts[0] + 79 + 22}")
    # The group 2 mask (plane bits 30..45) runs past the end of the data.
    cut = (starts[0] + 36) // 8
    write("fba-group-mask-past-the-end.fba", data[:cut], f"cut at byte {cut}, inside the group 2 mask from bit {starts[0] + 30}")
    data = bytearray(fba_bits([intra])[0])
    data[9] = 0x13  # visual_object_type 0010, still texture
    write("fba-visual-object-not-fba.fba", bytes(data), "visual_object_type at bit 73")
    # An inter plane whose viseme_select1 difference (+14, the widest the inter alphabet allows)
    # takes select 3 to 17, past 14: a range that overflows (fap_quant 0, FAP 1 only).
    viseme_intra = ("1 01 1 00011001 0000 0 0 0 00000 1 01 10 1 00 1 00 1 00 1 00 1 00 1 00 1 00 1 00 1 00 0 0 0000 "
                    "110001000001110 1 01")
    viseme_inter = "0 01 0 " + fba_vectors.segment([(29, 28), (29, 14), (127, 63)]) + " 0 01"
    data, starts = fba_bits([viseme_intra, viseme_inter])
    write("fba-viseme-select-leaves-its-range.fba", data, f"the inter FAP 1 segment at bit {starts[1] + 4}")
    data = bytearray(fba_bits([intra])[0])
    data[13] = 0xB6  # a VOP start code where fba_object_start_code belongs
    write("fba-video-start-code.fba", bytes(data), "start code 0x000001B6 at byte 10")
    data = bytearray(fba_bits([intra])[0])
    data[18] = 0x03  # the pre-standard plane start code 0x00000103
    write("fba-legacy-plane-start-code.fba", bytes(data), "start code 0x00000103 at byte 15")


def png_chunk(kind, body):
    # PNG §5.3: length, type, data, CRC over type and data.
    return u32(len(body)) + kind + body + u32(zlib.crc32(kind + body) & 0xFFFFFFFF)


def png_file(width, height, colour_type, idat):
    ihdr = u32(width) + u32(height) + bytes([8, colour_type, 0, 0, 0])
    return (b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) + png_chunk(b"IDAT", idat) +
            png_chunk(b"IEND", b""))


def image_files():
    # A header claiming 10^10 RGBA pixels over a few bytes of data: refused before decoding.
    write("image-png-size-past-the-limit.png", png_file(100000, 100000, 6, zlib.compress(b"\x00" * 64)),
          "IHDR width and height at bytes 16 and 20")
    # 4x4 RGB: 4 rows of filter byte + 12 bytes, compressed, then cut to half.
    rows = b"".join(b"\x00" + bytes(range(12)) for _ in range(4))
    stream = zlib.compress(rows)
    write("image-png-idat-cut-short.png", png_file(4, 4, 2, stream[:len(stream) // 2]),
          f"IDAT holds {len(stream) // 2} of {len(stream)} zlib bytes")
    # A second IDAT whose length field claims 1.7 GB over the 9 bytes left: refused before stb
    # would size its buffer from the claim.
    first = png_chunk(b"IDAT", stream[:12])
    claimed = u32(0x66000C49) + b"IDAT" + stream[12:21]
    png = b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", u32(4) + u32(4) + bytes([8, 2, 0, 0, 0]))
    write("image-png-chunk-length-past-eof.png", png + first + claimed, f"second IDAT at byte {len(png) + len(first)}")
    # ISO/IEC 10918-1 §B.2: SOI, APP0 (JFIF), SOF0 for 16x16 grey, EOI: a frame with no scan.
    app0 = b"\xff\xe0" + u16(16) + b"JFIF\x00\x01\x01\x00\x00\x01\x00\x01\x00\x00"
    sof0 = b"\xff\xc0" + u16(11) + bytes([8]) + u16(16) + u16(16) + bytes([1, 1, 0x11, 0])
    write("image-jpeg-frame-without-scan.jpg", b"\xff\xd8" + app0 + sof0 + b"\xff\xd9", "SOF0 at byte 20, no SOS")
    # §B.2.4.2: a DHT table of 16 x 17 = 272 codes, more than the 256 a table holds (stb 2.27 would
    # write the 257th code length past its array).
    table = bytes([0x00]) + bytes([17] * 16) + bytes(range(256)) + bytes(16)
    dht = b"\xff\xc4" + u16(2 + len(table)) + table
    sos = b"\xff\xda" + u16(8) + bytes([1, 1, 0x00, 0, 63, 0])
    write("image-jpeg-huffman-table-over-256-codes.jpg", b"\xff\xd8" + app0 + sof0 + dht + sos + b"\x00\xff\xd9",
          f"DHT table at byte {2 + len(app0) + len(sof0) + 4}")
    # stb takes SOI after fill bytes, so the same table behind two of them is refused too.
    write("image-jpeg-fill-before-soi-then-huffman-table-over-256-codes.jpg",
          b"\xff\xff\xff\xd8" + app0 + sof0 + dht + sos + b"\x00\xff\xd9",
          f"DHT table at byte {4 + len(app0) + len(sof0) + 4}")


def glb(json_text, binary=b""):
    """A glTF 2.0 binary (glTF 2.0 §4.4): header, JSON chunk padded with spaces, BIN chunk."""
    body = json_text.encode()
    body += b" " * ((4 - len(body) % 4) % 4)
    chunks = u32le(len(body)) + b"JSON" + body
    if binary:
        binary += b"\0" * ((4 - len(binary) % 4) % 4)
        chunks += u32le(len(binary)) + b"BIN\0" + binary
    return b"glTF" + u32le(2) + u32le(12 + len(chunks)) + chunks


def u32le(v):
    return struct.pack("<I", v)


def face_model_files():
    minimal = '{"asset":{"version":"2.0"},"extras":{"m4face":{"version":1}}}'
    whole = glb(minimal)
    write("face-model-json-chunk-past-eof.glb", whole[:len(whole) - 8], "JSON chunk cut 8 bytes short")
    write("face-model-without-meshes.glb", whole, "valid container, no meshes")


def main():
    os.makedirs(OUT, exist_ok=True)
    # Files the fuzzers found (*.fuzz) are kept; everything else, and the .fuzz files of
    # bifs_files(), is rewritten.
    for name in os.listdir(OUT):
        if not name.endswith(".fuzz"):
            os.remove(os.path.join(OUT, name))
    mp4_files()
    od_track_files()
    od_files()
    dsi_and_sl_files()
    bifs_files()
    fap_files()
    fba_files()
    image_files()
    face_model_files()
    print("\n".join(REPORT))
    return 0


if __name__ == "__main__":
    sys.exit(main())
