"""Figures in the spirit of the paper's Figs 6-8, and control surfaces."""
from pathlib import Path

import numpy as np

from hfuzzy_nav.core.reference import wrap_array


def pyplot():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def run_figures(run, out_dir, title=''):
    """PNG figures of a RunData; returns their paths."""
    plt = pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ref, tr = run.reference, run.truth
    tr = tr[tr[:, 0] >= 0.0]
    t = tr[:, 0]
    rx, ry, rth, rv, rw = ref.at_times(t)
    dist, _, tangent, _ = ref.nearest(tr[:, 1], tr[:, 2])
    paths = []

    fig, ax = plt.subplots(figsize=(7, 6))
    ax.plot(ref.x, ref.y, 'k--', label='reference path')
    ax.plot(tr[:, 1], tr[:, 2], 'C0', label=f'robot ({run.truth_topic})')
    if run.odom.size:
        od = run.odom[run.odom[:, 0] >= 0.0]
        ax.plot(od[:, 1], od[:, 2], 'C1:', label='odometry estimate')
    stride = max(1, int(round(0.5 / max(np.median(np.diff(t)), 1e-3))))
    ax.plot(tr[::stride, 1], tr[::stride, 2], 'C0.', ms=4, label='robot every 0.5 s')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_title(f'{title}: trajectory'.strip(': '))
    ax.grid(True, alpha=0.3)
    ax.legend()
    paths.append(save_figure(fig, out / 'trajectory.png'))

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(t, np.hypot(rx - tr[:, 1], ry - tr[:, 2]), label='position error (same instant)')
    a1.plot(t, dist, label='cross-track error (nearest path point)')
    a1.set_ylabel('error (m)')
    a1.legend()
    a1.grid(True, alpha=0.3)
    a1.set_title(f'{title}: tracking errors'.strip(': '))
    a2.plot(t, wrap_array(tr[:, 3] - tangent), label='heading - path tangent')
    a2.set_ylabel('orientation error (rad)')
    a2.set_xlabel('time since the path started (s)')
    a2.legend()
    a2.grid(True, alpha=0.3)
    paths.append(save_figure(fig, out / 'errors.png'))

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    cmd = run.cmd[run.cmd[:, 0] >= 0.0] if run.cmd.size else run.cmd
    a1.plot(t, tr[:, 4], label='robot v')
    a1.plot(t, rv, 'k--', label='reference v_r')
    if cmd.size:
        a1.plot(cmd[:, 0], cmd[:, 1], 'C2', alpha=0.7, label='command v_d (cmd_vel)')
    a1.set_ylabel('linear velocity (m/s)')
    a1.legend()
    a1.grid(True, alpha=0.3)
    a1.set_title(f'{title}: velocities'.strip(': '))
    a2.plot(t, tr[:, 5], label='robot w')
    a2.plot(t, rw, 'k--', label='reference w_r')
    if cmd.size:
        a2.plot(cmd[:, 0], cmd[:, 2], 'C2', alpha=0.7, label='command w_d (cmd_vel)')
    a2.set_ylabel('angular velocity (rad/s)')
    a2.set_xlabel('time since the path started (s)')
    a2.legend()
    a2.grid(True, alpha=0.3)
    paths.append(save_figure(fig, out / 'velocities.png'))

    fig, ax = plt.subplots(figsize=(8, 4))
    volts = run.volts[run.volts[:, 0] >= 0.0] if run.volts.size else run.volts
    if volts.size:
        ax.plot(volts[:, 0], volts[:, 1], label='left')
        ax.plot(volts[:, 0], volts[:, 2], label='right')
    ax.set_xlabel('time since the path started (s)')
    ax.set_ylabel('wheel voltage (V)')
    ax.set_title(f'{title}: wheel voltages'.strip(': '))
    ax.legend()
    ax.grid(True, alpha=0.3)
    paths.append(save_figure(fig, out / 'voltages.png'))
    return paths


def heatmap(path, x, y, z, xlabel, ylabel, zlabel, title):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    mesh = ax.pcolormesh(x, y, z, shading='auto', cmap='coolwarm' if z.min() < 0 < z.max() else 'viridis')
    fig.colorbar(mesh, ax=ax, label=zlabel)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    return save_figure(fig, path)


def save_figure(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return Path(path)
