"""Machine and package versions, stated in every benchmark's output."""

import os
import platform
from importlib import metadata


def machine_report(packages=("numpy", "scipy", "numba")):
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), cpu)
    except OSError:
        pass
    versions = []
    for name in packages:
        try:
            versions.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            versions.append(f"{name} (absent)")
    return (f"Machine: {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}; "
            + ", ".join(versions))
