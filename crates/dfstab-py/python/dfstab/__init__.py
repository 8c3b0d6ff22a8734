from ._dfstab import *
