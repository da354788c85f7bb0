# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Cut bags (report/repair.py, ``suspension reindex``, ``suspension report``): files cut at bytes.

A good bag is written as the recorder writes one (the rosbags writer, flushed with the
recorder's own :func:`~active_suspension.report.repair.flush_writer` every few steps, its
early ``metadata.yaml`` from :func:`~active_suspension.report.repair.write_metadata`), its
MCAP file is then cut at many byte offsets, as a SIGKILL or a lost machine leaves it. The
truth for each cut is known: the byte offset each flush ended at and the messages written
before it. So the repair must recover every message of every chunk that ends before the cut,
in order and byte for byte, and the complete messages of the chunk the cut falls in (never
one more), never crash, and name the file and the problem when nothing can be recovered.

"""

import re
import shutil

from active_suspension.cli.main import main as suspension_main
from active_suspension.report import repair
from active_suspension.report.bag import read_topics, UNTRUSTED_NOTE
from active_suspension.report.document import write_report
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, ReaderError
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores
import yaml

STORE = get_typestore(Stores.ROS2_JAZZY)
STEPS = 600
FLUSH_EVERY = 40   # steps between flushes: 15 chunks
POINTS = ('front', 'center', 'rear')


def _state(k):
    types = STORE.types
    stamp = types['builtin_interfaces/msg/Time'](sec=k // 1000, nanosec=(k % 1000) * 10 ** 6)
    return types['sensor_msgs/msg/JointState'](
        header=types['std_msgs/msg/Header'](stamp=stamp, frame_id=''), name=list(POINTS),
        position=np.array([1e-4 * np.sin(k / 50.0), 0.0, -1e-4 * np.sin(k / 50.0)]),
        velocity=np.zeros(3), effort=np.zeros(3))


def write_bag(path, compressed=False):
    """
    Write a bag of ``STEPS`` steps as the recorder does; return (bag, written, boundaries).

    ``written``: (topic, time [ns], data) in order; ``boundaries``: (file size after the
    flush, messages written before it) for each flush.

    """
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    if compressed:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    writer.open()
    repair.write_metadata(writer)
    state = writer.add_connection('/suspension/state', 'sensor_msgs/msg/JointState',
                                  typestore=STORE)
    clock = writer.add_connection('/clock', 'rosgraph_msgs/msg/Clock', typestore=STORE)
    repair.write_metadata(writer)
    written, boundaries = [], []
    for k in range(STEPS):
        stamp = k * 10 ** 6
        for connection, message in (
                (clock, STORE.types['rosgraph_msgs/msg/Clock'](clock=_state(k).header.stamp)),
                (state, _state(k))):
            data = STORE.serialize_cdr(message, connection.msgtype)
            writer.write(connection, stamp, data)
            written.append((connection.topic, stamp, bytes(data)))
        if k % FLUSH_EVERY == FLUSH_EVERY - 1:
            boundaries.append((repair.flush_writer(writer), len(written)))
            repair.write_metadata(writer)
    writer.set_custom_data(repair.RECORDING_KEY, repair.CLOSED)
    writer.close()
    return path, written, boundaries


@pytest.fixture(scope='module')
def good_bag(tmp_path_factory):
    return write_bag(tmp_path_factory.mktemp('good') / 'good')


def cut_copy(bag, directory, offset, keep_metadata=True):
    """Copy ``bag`` into ``directory`` with its MCAP file cut after ``offset`` bytes."""
    cut = directory / bag.name
    cut.mkdir()
    data = (bag / f'{bag.name}.mcap').read_bytes()
    (cut / f'{bag.name}.mcap').write_bytes(data[:offset])
    if keep_metadata:
        metadata = yaml.safe_load((bag / 'metadata.yaml').read_text())
        metadata['rosbag2_bagfile_information']['custom_data'][repair.RECORDING_KEY] = \
            repair.RECORDING
        (cut / 'metadata.yaml').write_text(yaml.safe_dump(metadata))
    return cut


def read_all(bag):
    with AnyReader([bag]) as reader:
        return [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]


def test_a_closed_bag_says_so_and_is_not_rebuilt(good_bag):
    bag, written, _ = good_bag
    state = repair.bag_state(bag)
    assert not state.cut and state.repaired is None
    assert state.metadata['custom_data'] == {repair.RECORDING_KEY: repair.CLOSED}
    assert not repair.reindex(bag).repaired
    assert read_all(bag) == sorted(written, key=lambda m: m[1])


# Offsets into the file: fractions of its length, and each side of chunk boundaries.
FRACTIONS = (0.03, 0.2, 0.37, 0.5, 0.61, 0.8, 0.97, 0.9999)


@pytest.mark.parametrize('where', [f'fraction {f}' for f in FRACTIONS] + [
    'at a chunk boundary', 'one byte past a boundary', 'one byte before a boundary',
    'no metadata.yaml'])
def test_the_repair_recovers_every_complete_chunk_and_message_before_the_cut(
        good_bag, tmp_path, where):
    bag, written, boundaries = good_bag
    size = (bag / f'{bag.name}.mcap').stat().st_size
    middle = boundaries[len(boundaries) // 2][0]
    offset = {'at a chunk boundary': middle, 'one byte past a boundary': middle + 1,
              'one byte before a boundary': middle - 1, 'no metadata.yaml': middle + 500}.get(
        where) or int(size * float(where.split()[-1]))
    cut = cut_copy(bag, tmp_path, offset, keep_metadata=where != 'no metadata.yaml')
    with pytest.raises((ReaderError, FileNotFoundError)):   # rosbags (as ros2 bag) refuses it
        Reader(cut).open()
    state = repair.bag_state(cut)
    assert state.cut, state
    result = repair.reindex(cut)
    assert result.repaired
    # every message of every chunk flushed before the cut, and never one that was not whole
    floor = max((count for end, count in boundaries if end <= offset), default=0)
    ceiling = next((count for end, count in boundaries if end > offset), len(written))
    recovered = read_all(cut)
    assert floor <= len(recovered) <= ceiling
    assert recovered == sorted(written[:len(recovered)], key=lambda m: m[1])
    # uncompressed: the whole messages of the chunk the cut fell in are recovered too
    extra, partial = len(recovered) - floor, result.scan.partial
    assert extra == partial or (partial == 0 and extra == FLUSH_EVERY * 2)
    if where == 'one byte before a boundary':
        assert extra == FLUSH_EVERY * 2 and partial == 0   # the chunk whole, its index cut
    if where == 'one byte past a boundary':
        assert extra == 0 and 'cut inside a record header' in result.scan.problem
    information = yaml.safe_load((cut / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']
    assert information['message_count'] == len(recovered)
    assert information['custom_data'][repair.RECORDING_KEY] == repair.CUT
    summary = yaml.safe_load(information['custom_data'][repair.CUT_KEY])
    assert summary['messages_recovered'] == len(recovered)
    assert summary['bytes_in_file'] == offset
    hashes = {t['topic_metadata']['name']: t['topic_metadata']['type_description_hash']
              for t in information['topics_with_message_count']}
    assert hashes['/suspension/state'] == STORE.hash_rihs01('sensor_msgs/msg/JointState')
    assert (cut / f'{bag.name}.mcap.cut').read_bytes() == \
        (bag / f'{bag.name}.mcap').read_bytes()[:offset]
    assert not repair.bag_state(cut).cut and repair.bag_state(cut).repaired is not None
    assert not repair.reindex(cut).repaired     # rebuilt once: a bag like any other


def test_a_cut_through_a_compressed_chunk_recovers_the_chunks_before_it(tmp_path):
    bag, written, boundaries = write_bag(tmp_path / 'zstd', compressed=True)
    end, count = boundaries[5]
    (tmp_path / 'cut').mkdir()
    cut = cut_copy(bag, tmp_path / 'cut', end + 100)
    result = repair.reindex(cut)
    assert result.scan.chunks == 6 and result.scan.partial == 0
    assert 'zstd compressed: none of its messages' in result.scan.problem
    assert read_all(cut) == sorted(written[:count], key=lambda m: m[1])


@pytest.mark.parametrize('offset, problem', [
    (0, 'not an MCAP file (0 bytes)'), (5, 'not an MCAP file (5 bytes)'),
    (30, 'no MCAP header record'),
    (60, 'nothing to recover: no channel before the cut (cut inside a chunk at byte 43'),
    (100, 'nothing to recover: no channel before the cut (cut inside a chunk at byte 43')])
def test_a_file_with_nothing_to_recover_is_named_with_its_problem(
        good_bag, tmp_path, offset, problem):
    bag, _, _ = good_bag
    cut = cut_copy(bag, tmp_path, offset)
    with pytest.raises(repair.RepairError, match=re.escape(problem)) as error:
        repair.reindex(cut)
    assert str(cut / f'{bag.name}.mcap') in str(error.value)
    assert (cut / f'{bag.name}.mcap').stat().st_size == offset     # left as it was


def test_a_file_that_is_no_mcap_is_refused(tmp_path):
    (tmp_path / 'bag').mkdir()
    (tmp_path / 'bag' / 'bag.mcap').write_bytes(b'not a bag at all, a text file' * 10)
    with pytest.raises(repair.RepairError, match='bag.mcap: not an MCAP file .*no MCAP magic'):
        repair.reindex(tmp_path / 'bag')
    with pytest.raises(repair.RepairError, match='no single MCAP storage file'):
        repair.reindex(tmp_path)


def test_report_reads_a_cut_bag_in_memory_and_says_it_was_cut(good_bag, tmp_path, capsys):
    bag, written, boundaries = good_bag
    end, count = boundaries[7]
    cut = cut_copy(bag, tmp_path, end, keep_metadata=False)
    series, counts = read_topics(cut)
    assert series.cut and counts == {'/suspension/state': count // 2, '/clock': count // 2}
    before = (cut / f'{bag.name}.mcap').read_bytes()
    assert suspension_main(['report', str(cut), '--out', str(tmp_path / 'report')]) == 0
    out = capsys.readouterr().out
    assert 'the recording was cut: bag cut (no metadata.yaml' in out
    assert f'{count} messages of 2 topics recovered in memory' in out
    last = (count // 2 - 1) / 1000
    assert f'suspension/state ends at t = {last:.3f} s ({count // 2} samples)' in out
    markdown = (tmp_path / 'report' / 'report.md').read_text()
    assert f'**{bag.name}: the recording was cut.** bag cut (no metadata.yaml' in markdown
    assert (cut / f'{bag.name}.mcap').read_bytes() == before    # in memory: left as it is
    assert list(cut.iterdir()) == [cut / f'{bag.name}.mcap']


def test_metadata_that_counts_fewer_messages_than_the_file_holds(good_bag, tmp_path):
    # The recorder's early metadata.yaml lags its file by up to a second: the file counts.
    bag, written, boundaries = good_bag
    end, count = boundaries[9]
    cut = cut_copy(bag, tmp_path, end + 2000)
    metadata = yaml.safe_load((cut / 'metadata.yaml').read_text())
    information = metadata['rosbag2_bagfile_information']
    information['message_count'] = 10
    for topic in information['topics_with_message_count']:
        topic['message_count'] = 5
    (cut / 'metadata.yaml').write_text(yaml.safe_dump(metadata))
    series, counts = read_topics(cut)
    assert series.cut and sum(counts.values()) > count
    assert 'its metadata.yaml says it was still being recorded' in series.notes[0]
    report = write_report([cut], tmp_path / 'report')
    (run,) = report.runs
    assert report.metrics[run.label]['samples'] == len(series['suspension/state'])


def test_reindex_from_the_command_line(good_bag, tmp_path, capsys):
    bag, _, boundaries = good_bag
    cut = cut_copy(bag, tmp_path, boundaries[3][0] + 10)
    assert suspension_main(['reindex', str(cut)]) == 0
    out = capsys.readouterr().out
    assert f'{cut}: cut (its metadata.yaml says it was still being recorded;' in out
    assert f'rebuilt with {boundaries[3][1]} messages of 2 topics' in out
    assert suspension_main(['reindex', str(cut)]) == 0
    assert 'the recording ended cleanly; nothing to rebuild' in capsys.readouterr().out
    empty = tmp_path / 'empty'
    shutil.copytree(cut, empty)
    (empty / f'{bag.name}.mcap').write_bytes(b'')
    (empty / 'metadata.yaml').unlink()
    assert suspension_main(['reindex', str(empty)]) == 2
    assert f'{empty / bag.name}.mcap: not an MCAP file (0 bytes)' in capsys.readouterr().err


def test_bringups_verdict_on_the_run_is_kept_in_the_bag_and_reported(good_bag, tmp_path):
    bag, _, _ = good_bag
    copy = tmp_path / bag.name
    shutil.copytree(bag, copy)
    assert repair.mark_run(copy, 'plant: foreign publisher on road/profile: /stranger')
    state = repair.bag_state(copy)
    assert not state.cut and state.run == 'plant: foreign publisher on road/profile: /stranger'
    assert state.metadata['custom_data'][repair.RECORDING_KEY] == repair.CLOSED  # kept
    series, _ = read_topics(copy)
    assert f'{UNTRUSTED_NOTE} plant: foreign publisher on road/profile: /stranger' in \
        series.notes
    assert read_all(copy) == read_all(bag)      # rosbags still opens it, unchanged
    assert not repair.mark_run(tmp_path / 'nothing', 'ok')
