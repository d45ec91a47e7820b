"""MCAP bags as rosbag2 writes them, with ``mcap`` and ``mcap-ros2-support``.

Written files carry ``ros2msg`` schemas named ``pkg/msg/Type`` with rosbag2's
concatenated definition text, ``cdr`` messages, every channel's
``offered_qos_profiles`` metadata (without it ``ros2 bag play`` falls back to default
QoS), and ``log_time`` from the message stamps, never the wall clock. Reading accepts a
file or a rosbag2 directory (``metadata.yaml`` with one or more ``.mcap`` files) and
reports, rather than raises, where a truncated or corrupt file stops being readable.
"""
from __future__ import annotations

import os
import struct
from dataclasses import dataclass

import yaml
from mcap.reader import make_reader
from mcap.records import MessageIndex
from mcap.writer import CompressionType, Writer
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.decoder import DecoderFactory

from .fastcdr import DECODERS as FAST_DECODERS
from .fastcdr import ENCODERS as FAST_ENCODERS
from .msgdefs import DEFINITIONS


def _top_fields(text: str) -> list[str]:
    """The top-level message's field lines of a ros2msg definition, comments and spacing
    dropped (what fixes its CDR layout)."""
    out = []
    for line in text.split('\n=====')[0].splitlines():
        line = line.split('#')[0].split()
        if line:
            out.append(' '.join(line))
    return out


class FastDecoderFactory(DecoderFactory):
    """mcap_ros2's decoders, with the fixed-layout ones of lugre_estimator.fastcdr for the
    input types whose schema is the standard ROS 2 definition; a message those cannot
    read goes to the generic decoder, so that what decodes, and how, does not change."""

    def decoder_for(self, message_encoding, schema):
        generic = super().decoder_for(message_encoding, schema)
        fast = FAST_DECODERS.get(schema.name) if schema is not None else None
        if generic is None or fast is None or schema.encoding != 'ros2msg' or \
                _top_fields(schema.data.decode(errors='replace')) != \
                _top_fields(DEFINITIONS[schema.name]):
            return generic

        def decode(data):
            try:
                return fast(data)
            except Exception:            # noqa: BLE001 - the generic decoder decides
                return generic(data)
        return decode


def _qos(reliability: int, durability: int = 2, depth: int = 10) -> str:
    """rosbag2's offered_qos_profiles YAML (history 1 keep-last, liveliness automatic,
    infinite durations); reliability 1 reliable / 2 best effort, durability 2 volatile."""
    inf = '    sec: 9223372036\n    nsec: 854775807\n'
    return (f'- history: 1\n  depth: {depth}\n  reliability: {reliability}\n'
            f'  durability: {durability}\n  deadline:\n{inf}  lifespan:\n{inf}'
            f'  liveliness: 1\n  liveliness_lease_duration:\n{inf}'
            '  avoid_ros_namespace_conventions: false')


QOS_SENSOR = _qos(2, depth=5)       # rclpy's qos_profile_sensor_data: best effort
QOS_RELIABLE = _qos(1, depth=10)


#: an MCAP Message record's head: opcode 0x05, record length, channel id, sequence, log
#: time, publish time (the record length counts the 22 bytes after it and the data)
_MESSAGE_HEAD = struct.Struct('<BQHIQQ').pack


class _Writer(Writer):
    """mcap's chunked Writer with the per-message work done in one place: the same
    statistics, chunk message index and record bytes as ``Writer.add_message``, without
    its Message record object and six buffer calls a message (3.3 -> 1.0 us a message,
    chunk compression included, on this machine). ``test_bags_and_replay.py`` checks the files
    byte for byte against the stock method. It reads mcap 1.6.0's private state
    (requirements.txt pins it); another version's fails that test loudly."""

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int,
                    sequence: int = 0):
        cb = self._Writer__chunk_builder
        if cb is None:
            return super().add_message(channel_id, log_time, data, publish_time, sequence)
        st = self._Writer__statistics
        if st.message_count == 0 or log_time < st.message_start_time:
            st.message_start_time = log_time
        if log_time > st.message_end_time:
            st.message_end_time = log_time
        st.channel_message_counts[channel_id] += 1
        st.message_count += 1
        if cb.num_messages == 0 or log_time < cb.message_start_time:
            cb.message_start_time = log_time
        if log_time > cb.message_end_time:
            cb.message_end_time = log_time
        index = cb.message_indices.get(channel_id)
        if index is None:
            index = cb.message_indices[channel_id] = MessageIndex(channel_id=channel_id,
                                                                  records=[])
        buf = cb.record_writer._buffer
        index.records.append((log_time, buf.tell()))
        cb.num_messages += 1
        buf.write(_MESSAGE_HEAD(0x05, 22 + len(data), channel_id, sequence, log_time,
                                publish_time))
        buf.write(data)
        if buf.tell() > self._Writer__chunk_size:
            self._Writer__finalize_chunk()


class BagWriter:
    """Write ROS 2 messages (as dicts) to an MCAP file the way rosbag2 does."""

    def __init__(self, path: str, compression: str = 'zstd', chunk_size: int = 128 * 1024):
        # Chunks of 128 KiB: a file cut short (a recorder that died) loses only its last
        # chunk; one large chunk would lose everything.
        self._file = open(path, 'wb')
        comp = CompressionType.ZSTD if compression == 'zstd' else CompressionType.NONE
        self._w = _Writer(self._file, compression=comp, chunk_size=chunk_size)
        self._w.start(profile='ros2', library='lugre_estimator')
        self._schemas = {}
        self._channels = {}
        self._seq = {}
        self.count = 0

    def _channel(self, topic: str, type_name: str, qos: str):
        key = topic
        if key in self._channels:
            return self._channels[key]
        if type_name not in self._schemas:
            text = DEFINITIONS[type_name]
            sid = self._w.register_schema(type_name, 'ros2msg', text.encode())
            enc = FAST_ENCODERS.get(type_name) or serialize_dynamic(type_name, text)[type_name]
            self._schemas[type_name] = (sid, enc)
        sid, enc = self._schemas[type_name]
        cid = self._w.register_channel(topic, 'cdr', sid,
                                       metadata={'offered_qos_profiles': qos})
        self._channels[key] = (cid, enc)
        return cid, enc

    def write(self, topic: str, type_name: str, message: dict, log_time_ns: int,
              qos: str = QOS_RELIABLE):
        cid, enc = self._channel(topic, type_name, qos)
        seq = self._seq.get(topic, 0)
        self._seq[topic] = seq + 1
        self._w.add_message(cid, log_time=int(log_time_ns), data=enc(message),
                            publish_time=int(log_time_ns), sequence=seq)
        self.count += 1

    def close(self):
        if self._file is not None:
            self._w.finish()
            self._file.close()
            self._file = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


@dataclass
class ReadError:
    """Where reading stopped: the file, the last good log time, and why."""

    path: str
    last_log_time_ns: int | None
    messages_read: int
    error: str

    def __str__(self):
        t = 'before the first message' if self.last_log_time_ns is None else \
            f'after log time {self.last_log_time_ns} ns'
        return (f'{self.path}: unreadable {t} ({self.messages_read} messages read): '
                f'{self.error}')


def bag_files(path: str) -> list[str]:
    """The .mcap files of a bag: the file itself, or a rosbag2 directory's files in order."""
    if os.path.isdir(path):
        meta = os.path.join(path, 'metadata.yaml')
        if os.path.exists(meta):
            with open(meta, encoding='utf-8') as f:
                info = (yaml.safe_load(f) or {}).get('rosbag2_bagfile_information', {})
            rel = info.get('relative_file_paths') or []
            files = [os.path.join(path, r) for r in rel if r.endswith('.mcap')]
            if files:
                return files
        files = sorted(os.path.join(path, f) for f in os.listdir(path) if f.endswith('.mcap'))
        if not files:
            raise FileNotFoundError(f'{path}: no .mcap files in this directory')
        return files
    if not os.path.exists(path):
        raise FileNotFoundError(f'{path}: no such file')
    return [path]


def read_messages(path: str, topics=None, errors: list | None = None):
    """Yield (topic, schema_name, log_time_ns, decoded message) in log-time order per file.

    A file that turns out truncated or corrupt ends its part of the stream; a
    :class:`ReadError` is appended to ``errors`` (when given) and reading goes on with
    the next file.
    """
    for fpath in bag_files(path):
        n, last = 0, None
        try:
            with open(fpath, 'rb') as f:
                reader = make_reader(f, decoder_factories=[FastDecoderFactory()])
                it = reader.iter_decoded_messages(topics=topics, log_time_order=True)
                for schema, channel, message, decoded in it:
                    n += 1
                    last = message.log_time
                    yield channel.topic, schema.name if schema else '', message.log_time, decoded
        except Exception as exc:          # noqa: BLE001 - any decoding failure ends this file
            if errors is None:
                raise
            errors.append(ReadError(fpath, last, n, f'{type(exc).__name__}: {exc}'))


def read_messages_streaming(path: str, errors: list | None = None, progress=None):
    """Like :func:`read_messages` but in file order, without the summary section: works
    on files truncated before their index (as a crashed recorder leaves them) and keeps
    memory flat. rosbag2 and this project write messages in log-time order.

    ``progress(bytes_read, bytes_total)`` is called every 10000 messages when given."""
    from mcap.stream_reader import StreamReader
    from mcap.records import Channel, Message, Schema
    files = bag_files(path)
    total = sum(os.path.getsize(p) for p in files)
    done = 0
    for fpath in files:
        # One factory per file: it caches decoders by schema id, and the files of a
        # split bag number their schemas each in their own order.
        factory = FastDecoderFactory()
        schemas, channels, decoders = {}, {}, {}
        n, last = 0, None
        try:
            with open(fpath, 'rb') as f:
                for rec in StreamReader(f, skip_magic=False).records:
                    if isinstance(rec, Schema):
                        schemas[rec.id] = rec
                    elif isinstance(rec, Channel):
                        channels[rec.id] = rec
                    elif isinstance(rec, Message):
                        ch = channels[rec.channel_id]
                        sc = schemas.get(ch.schema_id)
                        dec = decoders.get(ch.schema_id)
                        if dec is None:
                            dec = factory.decoder_for(ch.message_encoding, sc)
                            decoders[ch.schema_id] = dec
                        n += 1
                        last = rec.log_time
                        if progress is not None and n % 10000 == 0:
                            progress(done + f.tell(), total)
                        yield ch.topic, sc.name if sc else '', rec.log_time, dec(rec.data)
        except Exception as exc:          # noqa: BLE001
            if errors is None:
                raise
            errors.append(ReadError(fpath, last, n, f'{type(exc).__name__}: {exc}'))
        done += os.path.getsize(fpath)
