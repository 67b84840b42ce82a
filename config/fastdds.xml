<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS settings of every Sarathi process (the `sarathi` script and the tests point
     FASTRTPS_DEFAULT_PROFILES_FILE here).

     Intra-process delivery is off: with it, Fast DDS 2.14 hands discovery data from one
     participant to every other participant of the same process under their locks, so a
     participant that deadlocks inside Fast DDS (seen in CI: a reader's heartbeat timer
     removed while the lease check of a remote participant waits for the same lock) blocks
     every other participant of that process as well, e.g. a test process or a client that
     opens several connections. Samples between participants of one process go through
     shared memory instead; components run one participant per process.

     Fast DDS's own log goes to stderr, all of it: by default it writes to stdout, where a
     warning (e.g. about a shared-memory port a killed process left locked) would land in
     the middle of what a command prints for scripts (`./sarathi param get` prints a value). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <log>
        <use_default>FALSE</use_default>
        <consumer>
            <class>StdoutErrConsumer</class>
            <property>
                <name>stderr_threshold</name>
                <value>Log::Kind::Info</value>
            </property>
        </consumer>
    </log>
    <library_settings>
        <intraprocess_delivery>OFF</intraprocess_delivery>
    </library_settings>
</dds>
