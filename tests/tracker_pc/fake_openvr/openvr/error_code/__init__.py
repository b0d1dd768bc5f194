"""The exceptions of pyopenvr's openvr.error_code that the fake raises (same names, same bases)."""


class OpenVRError(Exception):
    pass


class ErrorCode(OpenVRError):
    error_index = {}

    def __init__(self, error_value, message=""):
        super().__init__(message)
        self.error_value = error_value


class InitError(ErrorCode):
    error_index = {}


class InitError_Init_HmdNotFound(InitError):
    pass


class InitError_Init_NoServerForBackgroundApp(InitError):
    pass


InitError.error_index[108] = InitError_Init_HmdNotFound
InitError.error_index[121] = InitError_Init_NoServerForBackgroundApp


class TrackedPropertyError(ErrorCode):
    error_index = {}


class TrackedProp_UnknownProperty(TrackedPropertyError):
    pass


class TrackedProp_InvalidDevice(TrackedPropertyError):
    pass
