"""A stand-in for an rclpy Node where a test needs only parameters, a logger and subscriptions
(no DDS, no rclpy.init): what the ros/ modules call on a node, recorded."""

from __future__ import annotations

from types import SimpleNamespace


class FakeLogger:
    def __init__(self):
        self.lines: list[tuple[str, str]] = []

    def info(self, text):
        self.lines.append(("info", text))

    def warn(self, text):
        self.lines.append(("warn", text))

    def error(self, text):
        self.lines.append(("error", text))


class FakePublisher:
    """Keeps what is published; ``subscribers``: the matched subscription count it reports."""

    def __init__(self, msg_type, topic, profile, event_callbacks=None):
        self.msg_type, self.topic, self.profile = msg_type, topic, profile
        self.event_callbacks, self.subscribers, self.sent = event_callbacks, 0, []

    def publish(self, msg):
        self.sent.append(msg)

    def get_subscription_count(self):
        return self.subscribers


class FakeTimer:
    def __init__(self, period_s, callback):
        self.period_s, self.callback, self.cancelled = period_s, callback, False

    def cancel(self):
        self.cancelled = True


class FakeNode:
    """``overrides``: parameter values as given on the command line (name -> value)."""

    def __init__(self, **overrides):
        self.overrides = overrides
        self.descriptors: dict = {}
        self.subscriptions: list[SimpleNamespace] = []
        self.timers: list[FakeTimer] = []
        self.logger = FakeLogger()

    def declare_parameter(self, name, default, descriptor):
        self.descriptors[name] = descriptor
        return SimpleNamespace(value=self.overrides.get(name, default))

    def get_logger(self):
        return self.logger

    def resolve_topic_name(self, topic):
        return topic if topic.startswith("/") else "/" + topic

    def create_subscription(self, msg_type, topic, callback, profile, **options):
        sub = SimpleNamespace(msg_type=msg_type, topic=topic, callback=callback, profile=profile, **options)
        self.subscriptions.append(sub)
        return sub

    def create_publisher(self, msg_type, topic, profile, event_callbacks=None):
        return FakePublisher(msg_type, topic, profile, event_callbacks)

    def create_timer(self, period_s, callback):
        self.timers.append(FakeTimer(period_s, callback))
        return self.timers[-1]

    def get_clock(self):
        from rclpy.clock import Clock, ClockType

        return Clock(clock_type=ClockType.STEADY_TIME)
