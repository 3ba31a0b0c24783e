"""A minimal writer of the XDF 1.0 format (https://github.com/sccn/xdf/wiki/Specifications), for
tests: file header, stream headers, sample chunks (every sample with its time stamp), footers."""
import struct
from xml.sax.saxutils import escape

import numpy as np

_FMT = {"float32": "<f4", "double64": "<f8", "int32": "<i4", "int8": "<i1"}


def _varlen(n):
    if n < 256:
        return b"\x01" + struct.pack("<B", n)
    if n < 2 ** 32:
        return b"\x04" + struct.pack("<I", n)
    return b"\x08" + struct.pack("<Q", n)


def _chunk(tag, content):
    body = struct.pack("<H", tag) + content
    return _varlen(len(body)) + body


def write_xdf(path, streams):
    """streams: list of dicts name, type, srate, fmt ('float32', 'double64', 'string'),
    stamps (n,), values (n, channels) array or list of strings."""
    out = [b"XDF:", _chunk(1, b'<?xml version="1.0"?><info><version>1.0</version></info>')]
    for sid, s in enumerate(streams, start=1):
        values = s["values"]
        nch = 1 if s["fmt"] == "string" else np.asarray(values).reshape(len(s["stamps"]), -1).shape[1]
        xml = (f'<?xml version="1.0"?><info><name>{escape(s["name"])}</name>'
               f'<type>{escape(s["type"])}</type><channel_count>{nch}</channel_count>'
               f'<nominal_srate>{float(s["srate"])}</nominal_srate>'
               f'<channel_format>{s["fmt"]}</channel_format>'
               f'<source_id>{escape(s["name"])}-src</source_id><created_at>0</created_at>'
               '<desc/></info>')
        out.append(_chunk(2, struct.pack("<I", sid) + xml.encode()))
    for sid, s in enumerate(streams, start=1):
        stamps = np.asarray(s["stamps"], dtype=float)
        for lo in range(0, len(stamps), 5000):             # several chunks per stream
            hi = min(lo + 5000, len(stamps))
            body = [struct.pack("<I", sid), _varlen(hi - lo)]
            if s["fmt"] == "string":
                for k in range(lo, hi):
                    b = s["values"][k].encode()
                    body += [b"\x08", struct.pack("<d", stamps[k]), _varlen(len(b)), b]
            else:
                v = np.asarray(s["values"], dtype=_FMT[s["fmt"]]).reshape(len(stamps), -1)
                for k in range(lo, hi):
                    body += [b"\x08", struct.pack("<d", stamps[k]), v[k].tobytes()]
            out.append(_chunk(3, b"".join(body)))
        out.append(_chunk(4, struct.pack("<I", sid) + struct.pack("<dd", stamps[-1], 0.0)))
        footer = (f'<?xml version="1.0"?><info><first_timestamp>{stamps[0]}</first_timestamp>'
                  f'<last_timestamp>{stamps[-1]}</last_timestamp>'
                  f'<sample_count>{len(stamps)}</sample_count></info>')
        out.append(_chunk(6, struct.pack("<I", sid) + footer.encode()))
    with open(path, "wb") as f:
        f.write(b"".join(out))
