"""Reading exocosim's MCAP results with the independent Python readers: `mcap` for the file
(summary, chunk indexes, lz4 or zstd chunks) and `mcap-ros2-support` for the CDR messages, decoded
from each channel's `ros2msg` schema alone; JSON channels (the Foxglove frames and scene)
with `json`.

Component channels come back keyed by the FMU variable names (the channel metadata
`variables` lists them in field order after `time`), so a message compares directly with
the CSV's `component.variable` columns.
"""

import json

from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory


class JsonDecoderFactory(McapDecoderFactory):
    def decoder_for(self, message_encoding, schema):
        return json.loads if message_encoding == "json" else None


def plain(value):
    """A decoded ROS 2 message as nested dicts and lists."""
    if hasattr(value, "__slots__") and not isinstance(value, (str, bytes)):
        return {k: plain(getattr(value, k)) for k in value.__slots__}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def by_variable(channel, message):
    """A component message keyed by the variable names of the channel's metadata."""
    names = json.loads(channel.metadata["variables"])
    fields = list(message)
    assert fields[0] == "time" and len(fields) == len(names) + 1, (channel.topic, fields)
    out = {"time": message["time"]}
    out.update(zip(names, (message[f] for f in fields[1:])))
    return out


def read_messages(path):
    """Every message through the indexed reader (summary, chunk indexes, log-time order) as
    `(topic, log_time, dict)`, and the summary."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[Ros2DecoderFactory(), JsonDecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None, f"{path} has no summary"
        out = []
        for _, channel, message, decoded in reader.iter_decoded_messages():
            m = decoded if channel.message_encoding == "json" else plain(decoded)
            if "variables" in channel.metadata:
                m = by_variable(channel, m)
            out.append((channel.topic, message.log_time, m))
        return out, summary
