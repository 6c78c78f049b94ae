"""Frames of one scene sharded across Dask distributed workers (``hrtgl batch``).

The client loads the scene and the display and resolves the rig once, so
every worker renders exactly the same rig; each task is one frame. A worker
process keeps one Renderer (its own headless EGL context) in a module-level
cache, created on its first frame and reused for every later frame of the
same job; all GL work of the process runs on one dedicated thread, because a
GL context is current on one thread only (a worker may run tasks on several).
Workers send the encoded PNG back and the client writes it atomically, so
the output folder needs to exist only where the client runs; the scene's
mesh files must be readable at the same path on every worker. With a video
asked for, the client encodes the finished PNGs in frame order afterwards
(encode_video), so a resumed batch yields the same video.

Without a scheduler address the client starts a ``dask.distributed.LocalCluster``
of local worker processes on 127.0.0.1.
"""
from __future__ import annotations

import os
import socket
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from .errors import HrtglError
from .manifest import BATCH_MANIFEST, Job, Manifest, Resumed, resume, write_frame

CONNECT_TIMEOUT_S = 30.0


# ------------------------------------------------------------------ worker side
_gl_thread: ThreadPoolExecutor | None = None
_gl_lock = threading.Lock()
_cache: dict = {}   # {"job": Job, "renderer": Renderer}: this process's one renderer


def _gl_executor() -> ThreadPoolExecutor:
    global _gl_thread
    with _gl_lock:
        if _gl_thread is None:
            _gl_thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix="hrtgl-gl")
        return _gl_thread


def _renderer_for(job: Job):
    """This process's Renderer for ``job``: created on first use, reused while the job is the same."""
    if _cache.get("job") != job:
        old = _cache.pop("renderer", None)
        _cache.pop("job", None)
        if old is not None:
            old.close()
        _cache["renderer"] = job.renderer()
        _cache["job"] = job
        _cache["frames"] = 0
    _cache["frames"] += 1
    return _cache["renderer"]


def _render(job: Job, frame: int) -> dict:
    from .output import make_quilt, png_bytes
    t0 = time.perf_counter()
    r = _renderer_for(job)
    reused = _cache["frames"] > 1
    panel = r.panel(frame)
    result = {"frame": frame, "timings_ms": r.timings, "panel_png": png_bytes(panel),
              "worker": f"{socket.gethostname()}:{os.getpid()}", "renderer_reused": reused,
              "renderer": r.renderer_string}
    if job.quilt:
        result["quilt_png"] = png_bytes(make_quilt(r.views(frame)))
    result["task_ms"] = (time.perf_counter() - t0) * 1e3
    return result


def render_frame(job: Job, frame: int) -> dict:
    """The task: one frame as PNG bytes (panel, and the quilt when asked), with timings."""
    return _gl_executor().submit(_render, job, frame).result()


# ------------------------------------------------------------------ client side
def parse_frames(text: str, scene_frames: int) -> range:
    """'A:B' (frames A .. B-1), 'A:' (to the scene's [animation] frames), or 'K' (frame K)."""
    s = text.strip()
    try:
        if ":" in s:
            a, b = s.split(":", 1)
            start = int(a) if a.strip() else 0
            stop = int(b) if b.strip() else scene_frames
        else:
            start = int(s)
            stop = start + 1
    except ValueError:
        raise HrtglError(f"--frames {text}: must be A:B (frames A to B-1), A: or a frame number") from None
    if start < 0 or stop <= start:
        raise HrtglError(f"--frames {text}: need 0 <= A < B (frames A to B-1)")
    if stop - start > 10**6:
        raise HrtglError(f"--frames {text}: at most 1000000 frames per batch")
    return range(start, stop)


def dask_distributed():
    """The dask.distributed module; HrtglError naming the extra where it is not installed
    (rendering and playing do not need it)."""
    try:
        import dask.distributed
    except ImportError:
        raise HrtglError("hrtgl batch needs dask[distributed], which is not installed: "
                         "pip install 'hrtgl[batch]'") from None
    return dask.distributed


def encode_video(job: Job, frames: range, out: Path, path: Path, fps: float, progress: bool = True) -> dict:
    """The batch's panels (quilts when ``job.quilt``) of ``frames``, read back from ``out`` in frame
    order, encoded into the video ``path`` (hrtgl.video: lossless panels, 4:2:0 quilts); returns
    its record."""
    from .quilts import read_image
    from .video import encode_images
    index = 1 if job.quilt else 0
    files = [out / job.files(f)[index] for f in frames]
    return encode_images(path, (read_image(f) for f in files), "quilt" if job.quilt else "panel", fps,
                         total=len(files), progress=progress)


def _local_cluster(workers: int):
    from dask.distributed import LocalCluster
    env = {}
    if "LP_NUM_THREADS" not in os.environ:   # share the cores between the workers' llvmpipe threads
        env["LP_NUM_THREADS"] = str(max(1, (os.cpu_count() or 1) // workers))
    import logging
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                        dashboard_address=None, silence_logs=logging.ERROR, env=env)


def connect(scheduler: str | None, workers: int):
    """(client, cluster or None). With a scheduler address, wait until ``workers`` workers joined."""
    Client = dask_distributed().Client
    if scheduler is None:
        cluster = _local_cluster(workers)
        return Client(cluster), cluster
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        raise HrtglError(f"--scheduler {scheduler}: cannot connect: {exc}") from None
    try:
        client.wait_for_workers(workers, timeout=CONNECT_TIMEOUT_S)
    except (TimeoutError, Exception) as exc:
        have = len(client.scheduler_info().get("workers", {}))
        client.close()
        raise HrtglError(f"--scheduler {scheduler}: {have} worker(s) joined within {CONNECT_TIMEOUT_S:g} s, "
                         f"--workers asks for {workers} (start them with: dask worker {scheduler} --nthreads 1)") \
            from None
    return client, None


def run_batch(job: Job, frames: range, out: Path, *, scheduler: str | None = None, workers: int = 2,
              force: bool = False, record: dict | None = None, progress: bool = True, say=print) -> dict:
    """Render ``frames`` of ``job`` on Dask workers into ``out``; resumable (complete PNGs are
    kept unless ``force``), every file written atomically. Returns the batch record, also
    written as out/batch.json: ``frames`` (an entry per complete frame, kept or new),
    ``rendered`` and ``skipped`` (frame numbers), ``workers`` (frames per worker)."""
    from tqdm import tqdm
    from .output import prepare_out_dir, remove_stale_temps
    dask_distributed()   # before the output folder is made
    out = prepare_out_dir(out)
    params = job.params()
    path = out / BATCH_MANIFEST
    found = Resumed({}, [], False) if force else resume(job, params, out, BATCH_MANIFEST, frames, unrecorded=True)
    remove_stale_temps(job.outputs(out, frames) + [path])   # what a killed run left half-written
    done = sorted(found.kept)
    todo = [f for f in frames if f not in found.kept]
    record = dict(record or {})
    record.update(params=params, skipped=done, rendered=[], workers={}, frames=[])
    manifest = Manifest(path, record, dict(found.kept))
    if done:
        say(f"batch: {len(done)} of {len(frames)} frames already complete in {out}, kept")
    if not todo:
        manifest.write()
        return record
    t0 = time.perf_counter()
    client, cluster = connect(scheduler, workers)
    try:
        info = client.scheduler_info().get("workers", {})
        record["scheduler"] = client.scheduler.address
        record["worker_count"] = len(info)
        say(f"batch: {len(todo)} frames on {len(info)} Dask worker(s) at {client.scheduler.address}")
        job_future = client.scatter(job, broadcast=True, hash=False)
        futures = client.map(render_frame, [job_future] * len(todo), todo, pure=False)
        frame_of = {fut.key: f for fut, f in zip(futures, todo)}
        from dask.distributed import as_completed
        bar = tqdm(total=len(todo), desc="batch", unit="frame", file=sys.stderr, disable=not progress)
        try:
            for fut in as_completed(futures):
                frame = frame_of[fut.key]
                try:
                    res = fut.result()
                except HrtglError as exc:
                    raise HrtglError(f"frame {frame}: {exc}") from None
                entry = write_frame(out, frame, job.files(frame), res.pop("panel_png"), res.pop("quilt_png", None))
                entry.update(res)
                record["rendered"] = sorted(record["rendered"] + [frame])
                record["workers"][res["worker"]] = record["workers"].get(res["worker"], 0) + 1
                manifest.add(entry)
                bar.update(1)
        finally:
            bar.close()
            for fut in futures:
                fut.cancel()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    record["wall_s"] = time.perf_counter() - t0
    manifest.write()
    return record
