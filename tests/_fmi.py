"""What the FMU tests share: a logger that collects an FMU's messages."""

import fmpy
from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)


class Logger:
    """Collects the FMU's log messages (status, text)."""

    def __init__(self):
        self.messages = []

        def log(env, instance, status, category, message):
            self.messages.append((status, message.decode(errors="replace")))

        self.cb = fmi2CallbackFunctions()
        self.cb.logger = fmi2CallbackLoggerTYPE(log)
        # fmpy's calloc/free have pointer-sized return types (a bare CDLL(None).calloc
        # returns int and would truncate 64-bit pointers)
        self.cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self.cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)

    def has(self, status, *needles):
        """A message of ``status`` containing every needle."""
        return any(st == status and all(n in m for n in needles) for st, m in self.messages)
