#!/usr/bin/python3
"""Reads a dataset written by `binpick dataset generate` the way the BOP toolkit's
bop_toolkit_lib/inout.py does (json with integer keys, arrays reshaped to 3x3 / 3x1, depth and
masks through imageio, ASCII PLY models line by line, the BOP19 results CSV split on commas),
and checks what it reads. It runs on Debian's python3 with python3-numpy, python3-imageio and
python3-png. This is our own code mirroring the toolkit's reading conventions; the toolkit
itself is not installable here (no PyPI).

Usage: bop_toolkit_compat.py BINPICK_BINARY SOURCE_DIR WORK_DIR
"""
import json
import os
import subprocess
import sys

import imageio
import numpy as np


def load_json(path, keys_to_int=False):
    def convert(x):
        return {int(k) if k.lstrip('-').isdigit() else k: v for k, v in x.items()}
    with open(path, 'r') as f:
        return json.load(f, object_hook=convert) if keys_to_int else json.load(f)


def load_ply_ascii(path):
    with open(path, 'rb') as f:
        n_pts = n_faces = 0
        props = []
        section = None
        while True:
            line = f.readline().decode('utf8').rstrip('\n').rstrip('\r')
            if line.startswith('element vertex'):
                n_pts, section = int(line.split()[-1]), 'vertex'
            elif line.startswith('element face'):
                n_faces, section = int(line.split()[-1]), 'face'
            elif line.startswith('property') and section == 'vertex':
                props.append(line.split()[-1])
            elif line.startswith('format'):
                assert 'ascii' in line or 'binary_little_endian' in line, line
            elif line.startswith('end_header'):
                break
        pts = np.zeros((n_pts, 3))
        for i in range(n_pts):
            elems = f.readline().decode('utf8').split()
            values = dict(zip(props, elems))
            pts[i] = [float(values['x']), float(values['y']), float(values['z'])]
        faces = np.zeros((n_faces, 3), int)
        for i in range(n_faces):
            elems = f.readline().decode('utf8').split()
            assert int(elems[0]) == 3, 'only triangles'
            faces[i] = [int(e) for e in elems[1:4]]
    return pts, faces


def load_bop_results(path):
    results = []
    with open(path) as f:
        for line_id, line in enumerate(f, 1):
            if line_id == 1 and 'scene_id,im_id,obj_id,score,R,t,time' in line:
                continue
            elems = line.split(',')
            assert len(elems) == 7, line
            results.append({
                'scene_id': int(elems[0]), 'im_id': int(elems[1]), 'obj_id': int(elems[2]),
                'score': float(elems[3]),
                'R': np.array(list(map(float, elems[4].split()))).reshape((3, 3)),
                't': np.array(list(map(float, elems[5].split()))).reshape((3, 1)),
                'time': float(elems[6])})
    return results


def main():
    binary, source, work = sys.argv[1:4]
    out = os.path.join(work, 'bop_compat')
    subprocess.run([binary, 'dataset', 'generate', '--part',
                    os.path.join(source, 'data/parts/tless/obj_25.stl'), '--scenes', '2',
                    '--parts-per-scene', '5', '--camera', 'vga', '--seed', '21', '--obj-id', '25',
                    '--out', out], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    cam = load_json(os.path.join(out, 'camera.json'))
    K = np.array([[cam['fx'], 0, cam['cx']], [0, cam['fy'], cam['cy']], [0, 0, 1]])
    models_info = load_json(os.path.join(out, 'models', 'models_info.json'), keys_to_int=True)
    assert list(models_info.keys()) == [25], models_info.keys()
    pts, faces = load_ply_ascii(os.path.join(out, 'models', 'obj_000025.ply'))
    info = models_info[25]
    assert abs(pts[:, 0].min() - info['min_x']) < 1e-3 and abs(np.ptp(pts[:, 2]) - info['size_z']) < 1e-3
    assert 50 < info['diameter'] < 100, info['diameter']  # obj_25 is about 76 mm across, in mm
    assert faces.max() < len(pts)
    checked = 0
    for scene_id in (0, 1):
        scene = os.path.join(out, 'test', '%06d' % scene_id)
        scene_camera = load_json(os.path.join(scene, 'scene_camera.json'), keys_to_int=True)
        scene_gt = load_json(os.path.join(scene, 'scene_gt.json'), keys_to_int=True)
        scene_gt_info = load_json(os.path.join(scene, 'scene_gt_info.json'), keys_to_int=True)
        for im_id, c in scene_camera.items():
            cam_K = np.array(c['cam_K']).reshape((3, 3))
            assert np.allclose(cam_K, K)
            R_w2c = np.array(c['cam_R_w2c']).reshape((3, 3))
            assert np.allclose(R_w2c @ R_w2c.T, np.eye(3), atol=1e-9)
            depth = imageio.imread(os.path.join(scene, 'depth', '%06d.png' % im_id)).astype(np.float32)
            assert depth.shape == (cam['height'], cam['width']), depth.shape
            depth_mm = depth * c['depth_scale']
            for gt_id, (gt, gi) in enumerate(zip(scene_gt[im_id], scene_gt_info[im_id])):
                R = np.array(gt['cam_R_m2c']).reshape((3, 3))
                t = np.array(gt['cam_t_m2c']).reshape((3, 1))
                assert gt['obj_id'] == 25
                assert np.allclose(R @ R.T, np.eye(3), atol=1e-9)
                mask = imageio.imread(os.path.join(scene, 'mask_visib', '%06d_%06d.png' % (im_id, gt_id)))
                assert set(np.unique(mask)) <= {0, 255}
                assert int((mask > 0).sum()) == gi['px_count_visib']
                full = imageio.imread(os.path.join(scene, 'mask', '%06d_%06d.png' % (im_id, gt_id)))
                assert int((full > 0).sum()) == gi['px_count_all']
                if gi['px_count_visib'] > 0:
                    # The part's centre projects inside its full silhouette's box, and the
                    # measured depth over its visible pixels is near the pose's depth.
                    uv = K @ t
                    u, v = uv[0, 0] / uv[2, 0], uv[1, 0] / uv[2, 0]
                    x, y, w, h = gi['bbox_obj']
                    assert x - 1 <= u <= x + w + 1 and y - 1 <= v <= y + h + 1, (u, v, gi['bbox_obj'])
                    d = depth_mm[mask > 0]
                    d = d[d > 0]
                    if len(d):
                        assert abs(np.median(d) - t[2, 0]) < info['diameter'], (np.median(d), t[2, 0])
                checked += 1
    assert checked == 10, checked
    # Results CSV as binpick writes it (the test data holds the GT as "estimates").
    results_path = os.path.join(work, 'bop_compat_results.csv')
    with open(results_path, 'w') as f:
        f.write('scene_id,im_id,obj_id,score,R,t,time\n')
        gt = load_json(os.path.join(out, 'test', '000000', 'scene_gt.json'), keys_to_int=True)[0][0]
        f.write('0,0,25,0.9,%s,%s,0.5\n' % (' '.join(map(str, gt['cam_R_m2c'])), ' '.join(map(str, gt['cam_t_m2c']))))
    assert len(load_bop_results(results_path)) == 1
    print('bop_toolkit_compat: 1 passed, 0 failed')


if __name__ == '__main__':
    main()
