"""The Frechet distance as the BEAT2 / pytorch-fid code computes it, with scipy.linalg.sqrtm.

Usage: frechet_reference.py cases.npz N   -> prints one distance per case (mu_a<i>, mu_b<i>,
cov_a<i>, cov_b<i>). An independent route to check the toolkit's eigen-decomposition one.
"""
import sys

import numpy as np
from scipy import linalg


def frechet(mu1, s1, mu2, s2, eps=1e-6):
    diff = mu1 - mu2
    covmean, _ = linalg.sqrtm(s1.dot(s2), disp=False)
    if not np.isfinite(covmean).all():
        offset = np.eye(s1.shape[0]) * eps
        covmean = linalg.sqrtm((s1 + offset).dot(s2 + offset))
    covmean = np.real(covmean)
    return diff.dot(diff) + np.trace(s1) + np.trace(s2) - 2 * np.trace(covmean)


def main():
    data = np.load(sys.argv[1])
    for i in range(int(sys.argv[2])):
        k = str(i)
        print(repr(float(frechet(data["mu_a" + k], data["cov_a" + k], data["mu_b" + k], data["cov_b" + k]))))


if __name__ == "__main__":
    main()
